"""sqfilm: quasi-static simulation of a super-quadric object falling through a soap film in a tube.

The C++ core (``sqfilm._core``) is loaded on first use, so that configuration and command-line
errors can be reported without it.
"""

from .angles import parse_angle
from .config import Config
from .results import EquilibriumResult

__version__ = "0.1.0"
__all__ = ["Config", "EquilibriumResult", "parse_angle", "equilibrium", "virtual_work", "reference",
           "__version__"]


def equilibrium(cfg, centre=None, R=None, attached=None):
    """The equilibrated film for a fixed pose; see :func:`sqfilm.equilibria.equilibrium`."""
    from .equilibria import equilibrium as _equilibrium

    return _equilibrium(cfg, centre=centre, R=R, attached=attached)


def virtual_work(cfg, centre=None, R=None, attached=None, step=2e-3):
    """Force and torque by virtual work; see :func:`sqfilm.equilibria.virtual_work`."""
    from .equilibria import virtual_work as _virtual_work

    return _virtual_work(cfg, centre=centre, R=R, attached=attached, step=step)


def __getattr__(name):
    if name == "reference":  # the numpy twin, imported on demand (it is not needed to run)
        import importlib

        return importlib.import_module(".reference", __name__)
    raise AttributeError(f"module 'sqfilm' has no attribute {name!r}")
