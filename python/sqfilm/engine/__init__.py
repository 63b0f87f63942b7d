"""The film carried from pose to pose.

* :mod:`.tracker` — :class:`~sqfilm.engine.tracker.FilmTracker`: warm starts, attach and detach;
* :mod:`.probe` — a prescribed vertical path of poses (no dynamics); :mod:`.paths` checks such a path;
* :mod:`.fall` — the quasi-static fall and its resumption from a run file.
"""
