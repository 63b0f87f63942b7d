"""sqfilm: quasi-static simulation of a super-quadric object falling through a soap film in a tube."""
