"""Many runs: the paper's studies as run lists, their outcomes, and sweeps that run them.

* :mod:`.catalogue` — the studies (shape, orientation, position, random) as lists of runs;
* :mod:`.outcomes` — one summary row per run, orientation classes, their fractions and intervals;
* :mod:`.sweep` — running a study on a local process pool or a Dask cluster, the summary table.
"""
