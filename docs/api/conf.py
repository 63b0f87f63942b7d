"""Sphinx configuration of the sqfilm API pages (``python -m sphinx -W -b html docs/api docs/_build/html``)."""

import sys
from pathlib import Path

# the sources in this checkout, whether or not sqfilm is installed (the C++ core is imported only
# by the functions that need it, so the pages build without it as well)
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))

import sqfilm  # noqa: E402

project = "sqfilm"
author = "The sqfilm developers"
copyright = "the sqfilm developers, GPL-3.0-or-later"
release = version = sqfilm.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc"]

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"  # the numpydoc sections give the types, with their units
# class members are documented by autodoc itself: no generated member tables
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "alabaster"
html_static_path = []
html_title = f"sqfilm {release}"
exclude_patterns = ["_build"]
