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

The names below are importable from ``sqfilm`` directly; those that need the C++ core, h5py or
matplotlib are loaded on first use, so that configuration and command-line errors can be reported
without them.
"""

from .core.angles import parse_angle
from .core.config import Config
from .core.results import EquilibriumResult
from .core.status import RunStatus, Status

__version__ = "0.1.0"

#: Public names loaded on first use: name -> (module, attribute).
_LAZY = {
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
    "runs_of": ("sqfilm.studies.catalogue", "runs_of"),
    "run_sweep": ("sqfilm.studies.sweep", "run_sweep"),
    "make_figures": ("sqfilm.analysis.figures", "make_figures"),
    "write_report": ("sqfilm.analysis.report", "write_report"),
}

__all__ = ["Config", "EquilibriumResult", "RunStatus", "Status", "parse_angle", "reference", "__version__",
           *_LAZY]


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
