"""Results read back and judged.

* :mod:`.rundata` — a sweep directory and its runs, read without modifying them;
* :mod:`.plotting` — drawing primitives on Agg canvases (films, trajectories);
* :mod:`.figures` — the paper's figures from sweeps and run files;
* :mod:`.report` — the paper's claims judged against the sweeps, written as markdown.
"""
