"""The reproduction report: the paper's claims judged against our sweeps.

:func:`write_report` reads a directory of sweep directories (``shape``, ``orientation``,
``position``, ``random``; any subset), draws the figures (:mod:`sqfilm.analysis.figures`) and writes
a markdown file with

* a header: the sqfilm version, and the resolution (edge, epsilon) of each sweep's base config;
* a table with one row per claim of :data:`CLAIMS`: the claim, the rule that judges it, our
  measured numbers, the verdict (``agrees`` / ``differs`` / ``not run``) and, where we differ, why
  we believe our number (a note citing docs/validation.md);
* the figures, embedded by relative paths.

The parts: :mod:`.rules` (the checks), :mod:`.tolerances` (their thresholds), :mod:`.claims` (the
table of claims), :mod:`.notes` (the notes, as data), :mod:`.markdown` (the writer). Every verdict
comes from a claim's rule applied to the summaries and trajectories: nothing is hard-coded.
``not run`` means the data a rule needs is absent.
"""

from .claims import CLAIMS, Claim, evaluate
from .markdown import report_files, write_report
from .rules import VERDICTS, Finding, NotRun, Results
from .tolerances import TOLERANCES, Tolerances

__all__ = ["write_report", "report_files", "CLAIMS", "Claim", "Finding", "NotRun", "Results", "evaluate", "VERDICTS",
           "Tolerances", "TOLERANCES"]
