"""The compiled C++ core, ``sqfilm._core``, loaded on first use.

Configuration and command-line errors are reported without it, so nothing imports the core at
module level: the layers call :func:`native` where they need it.
"""

from __future__ import annotations

from types import ModuleType

__all__ = ["native"]


def native() -> ModuleType:
    """The ``sqfilm._core`` module (an ImportError if the package was installed without it).

    Returns
    -------
    module
        ``sqfilm._core``.
    """
    from .. import _core

    return _core
