"""How a run (a fall or a probe) stands or ended: one enum, and the text a run file stores.

A run file's ``status`` attribute is the text of a :class:`RunStatus`: the kind's value, followed
for failures by ``": "`` and the reason (``"failed: step 12 (z0 = 5.1000): ..."``). A fall now
slides along the tube's wall and base (docs/model.md, "Contact with the tube"); run files written
before that ended a fall that came within d_c of them with a failure whose reason begins with
:data:`BOUNDARY_REASON`: an end of that model, not of the solver (running it again with that
sqfilm ended there again), which :meth:`RunStatus.parse` tells apart as ``REACHED_BOUNDARY``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

__all__ = ["Status", "RunStatus", "BOUNDARY_REASON"]

#: How the reason of a run that brought the object within d_c of the wall or the base begins.
BOUNDARY_REASON = "the object reached the "


class Status(enum.Enum):
    """The kinds of run status."""

    RUNNING = "running"  #: a writer has the file open, or was killed
    STOPPED = "stopped"  #: interrupted (Ctrl-C); resumable
    COMPLETED = "completed"  #: reached max_steps (a probe: its last pose) before detaching
    DETACHED = "detached"  #: the normal end of a fall: the film detached and is flat again
    RESTED = "rested"  #: the object came to rest on the base, held there by a film it had not left
    HELD = "held"  #: the object came to rest off the base, held by a film (the film's force balances its weight)
    REACHED_BOUNDARY = "reached_boundary"  #: (older files) the object came within d_c of the tube
    FAILED = "failed"  #: the solver failed, or the run could not go on

    @property
    def finished(self) -> bool:
        """A run that ended on its own with usable data (detached, at rest, or ran to its last step)."""
        return self in (Status.DETACHED, Status.COMPLETED, Status.RESTED, Status.HELD)

    @property
    def resumable(self) -> bool:
        """A run that a resume continues (interrupted or killed while writing)."""
        return self in (Status.RUNNING, Status.STOPPED)

    @property
    def failed(self) -> bool:
        """A solver failure (not an end at the wall or base)."""
        return self is Status.FAILED


@dataclass(frozen=True)
class RunStatus:
    """A :class:`Status` with its reason (empty unless it failed or reached the boundary).

    Parameters
    ----------
    kind : Status
        The kind of status.
    reason : str, optional
        Why it failed or where it reached the boundary (one line).
    """

    kind: Status
    reason: str = ""

    def __post_init__(self) -> None:
        reason = " ".join(str(self.reason).split())
        object.__setattr__(self, "reason", reason)
        if self.kind in (Status.FAILED, Status.REACHED_BOUNDARY) and not reason:
            raise ValueError(f"a {self.kind.value} status needs a reason")
        if self.kind is Status.REACHED_BOUNDARY and not reason.startswith(BOUNDARY_REASON):
            raise ValueError(f"the reason of a {self.kind.value} status must begin with {BOUNDARY_REASON!r}")

    @classmethod
    def failure(cls, reason: str) -> "RunStatus":
        """A failure; one whose reason says the object reached the wall or base is that outcome.

        Parameters
        ----------
        reason : str
            What went wrong.

        Returns
        -------
        RunStatus
            A ``failed`` (or ``reached_boundary``) status.
        """
        reason = " ".join(str(reason).split())
        return cls(Status.REACHED_BOUNDARY if reason.startswith(BOUNDARY_REASON) else Status.FAILED, reason)

    @classmethod
    def parse(cls, text: str) -> "RunStatus":
        """The status stored as ``text`` in a run file; ValueError for text no writer produces.

        Parameters
        ----------
        text : str
            A status as stored (``detached``, ``failed: <reason>``, ...).

        Returns
        -------
        RunStatus
            The status.
        """
        text = " ".join(str(text).split())
        if text.startswith("failed: "):
            return cls.failure(text[len("failed: "):])
        for kind in (Status.RUNNING, Status.STOPPED, Status.COMPLETED, Status.DETACHED, Status.RESTED, Status.HELD):
            if text == kind.value:
                return cls(kind)
        raise ValueError(f"{text!r} is not a run status (running, stopped, completed, detached, rested, held or "
                         "failed: <reason>)")

    @property
    def text(self) -> str:
        """What a run file stores."""
        if self.kind in (Status.FAILED, Status.REACHED_BOUNDARY):
            return f"failed: {self.reason}"
        return self.kind.value

    def __str__(self) -> str:
        return self.text

    @property
    def finished(self) -> bool:
        """Whether the run ended on its own with usable data (detached, rested, held or completed).

        Returns
        -------
        bool
            See :attr:`Status.finished`.
        """
        return self.kind.finished

    @property
    def resumable(self) -> bool:
        """Whether a resume continues the run (stopped, or running after a kill).

        Returns
        -------
        bool
            See :attr:`Status.resumable`.
        """
        return self.kind.resumable

    @property
    def failed(self) -> bool:
        """Whether the run failed in the solver (not at the wall or base).

        Returns
        -------
        bool
            See :attr:`Status.failed`.
        """
        return self.kind.failed
