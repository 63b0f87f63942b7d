"""The model and one equilibrium.

* :mod:`.config` — :class:`~sqfilm.core.config.Config`, every parameter with its range and units;
* :mod:`.angles` — angles given as text (``0.3pi``, ``pi/4``), parsed, never evaluated;
* :mod:`.rotations` — the one set of rotation helpers (initial orientation, fall step, sampling);
* :mod:`.status` — how a run stands or ended (:class:`~sqfilm.core.status.RunStatus`);
* :mod:`.native` — the C++ core, loaded on first use;
* :mod:`.equilibria` — one pose: the initial film, continuation, the solve, virtual work;
* :mod:`.results` — the result of one equilibrium.
"""
