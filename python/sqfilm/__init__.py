"""sqfilm: quasi-static simulation of a super-quadric object falling through a soap film in a tube.

The layers, bottom to top (each imports only those below it):

* :mod:`sqfilm.core` — the model and one equilibrium: :class:`Config`, angles, rotations, run
  statuses, :func:`equilibrium`, :func:`virtual_work` (over the C++ core ``sqfilm._core``);
* :mod:`sqfilm.io` — run files (HDF5 trajectories and checkpoints), the recorder, mesh export;
* :mod:`sqfilm.engine` — the film carried from pose to pose: the tracker, the prescribed
  descent (:func:`probe`) and the quasi-static fall (:func:`simulate`, :func:`resume`);
* :mod:`sqfilm.studies` — the paper's studies as lists of runs, their outcomes, sweeps;
* :mod:`sqfilm.analysis` — reading results back, the figures, the reproduction report;
* :mod:`sqfilm.cli` — the ``sqfilm`` command; :mod:`sqfilm.reference` — the numpy twin of the core.

The names below are importable from ``sqfilm`` directly. Each is loaded on first use: importing
``sqfilm`` itself loads nothing else (not even numpy), so that the command line can report
configuration errors without the C++ core, h5py or matplotlib, and Ctrl-C while it starts up.
"""

__version__ = "0.1.0"

#: Public names loaded on first use: name -> (module, attribute).
_LAZY = {
    "Config": ("sqfilm.core.config", "Config"),
    "parse_angle": ("sqfilm.core.angles", "parse_angle"),
    "EquilibriumResult": ("sqfilm.core.results", "EquilibriumResult"),
    "RunStatus": ("sqfilm.core.status", "RunStatus"),
    "Status": ("sqfilm.core.status", "Status"),
    "equilibrium": ("sqfilm.core.equilibria", "equilibrium"),
    "virtual_work": ("sqfilm.core.equilibria", "virtual_work"),
    "VirtualWork": ("sqfilm.core.equilibria", "VirtualWork"),
    "FilmTracker": ("sqfilm.engine.tracker", "FilmTracker"),
    "FilmState": ("sqfilm.engine.tracker", "FilmState"),
    "probe": ("sqfilm.engine.probe", "probe"),
    "descent_poses": ("sqfilm.engine.probe", "descent_poses"),
    "simulate": ("sqfilm.engine.fall", "simulate"),
    "resume": ("sqfilm.engine.fall", "resume"),
    "Trajectory": ("sqfilm.io.recorder", "Trajectory"),
    "load": ("sqfilm.io.h5io", "load"),
    "TrajectoryWriter": ("sqfilm.io.h5io", "TrajectoryWriter"),
    "export_snapshot": ("sqfilm.io.export", "export_snapshot"),
    "export_series": ("sqfilm.io.series", "export_series"),
    "runs_of": ("sqfilm.studies.catalogue", "runs_of"),
    "run_sweep": ("sqfilm.studies.sweep", "run_sweep"),
    "make_figures": ("sqfilm.analysis.figures", "make_figures"),
    "make_movie": ("sqfilm.analysis.movie", "make_movie"),
    "run_info": ("sqfilm.analysis.runinfo", "run_info"),
    "write_report": ("sqfilm.analysis.report", "write_report"),
}

__all__ = ["reference", "__version__", *_LAZY]


def __getattr__(name):
    import importlib

    if name in _LAZY:
        module, attribute = _LAZY[name]
        value = getattr(importlib.import_module(module), attribute)
        globals()[name] = value
        return value
    if name == "reference":  # the numpy twin (it is not needed to run)
        return importlib.import_module(".reference", __name__)
    raise AttributeError(f"module 'sqfilm' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
