"""The paper's claims (its sections 3.1-3.3 and conclusions), each with the rule that judges it.

A :class:`Claim` holds the paper's words, our rule in words (a format string over the fields of
:class:`~sqfilm.analysis.report.tolerances.Tolerances`, so the text always states the threshold the
check uses), the check itself (:mod:`sqfilm.analysis.report.rules`) and the note shown where we
differ (:mod:`sqfilm.analysis.report.notes`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, List, Tuple

from . import notes, rules
from .notes import Note
from .rules import Finding, NotRun, Results
from .tolerances import TOLERANCES, Tolerances

__all__ = ["Claim", "CLAIMS", "evaluate"]


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: key (S1, O3, ...), its section, its words, our rule, check and note.

    Parameters
    ----------
    key : str
        Its key (``S1``, ``O3``, ...).
    section : str
        The paper's section.
    claim : str
        The paper's words.
    rule : str
        Our rule in words (a format string over the fields of Tolerances).
    check : callable
        ``check(results, tolerances) -> Finding``.
    note : Note, optional
        Shown where we differ.
    """

    key: str
    section: str
    claim: str
    rule: str
    check: Callable[[Results, Tolerances], Finding]
    note: Note = notes.GENERIC

    def rule_text(self, tol: Tolerances = TOLERANCES) -> str:
        """The rule in words with the thresholds of ``tol`` filled in.

        Parameters
        ----------
        tol : Tolerances, optional
            The thresholds.

        Returns
        -------
        str
            The rule.
        """
        return self.rule.format(**dataclasses.asdict(tol))


CLAIMS: Tuple[Claim, ...] = (
    # 3.1
    Claim("S1", "3.1", "Attachment occurs close to z0 ≈ 6 (film near z = 5).",
          "every shape run attaches with |z0 − 6| ≤ {attach_z}", rules.check_attach_height, notes.GENERIC),
    Claim("S2", "3.1", "The network drag just after attachment seems independent of λ (fig. 2c).",
          "(max − min)/mean of |Fn_z| after attachment over λ ≤ {independent_spread:.0%}",
          rules.check_attach_force_independent, notes.ATTACH),
    Claim("S3", "3.1", "|Fn_z| instantaneously before detachment increases with λ (fig. 2c).",
          "|Fn_z| before detachment increasing in λ from the first to the last, no neighbour lower by more "
          "than the measure's noise ({detach_force_noise:.1%})", rules.check_detach_force_increases, notes.GENERIC),
    Claim("S4", "3.1", "The network drag before detachment tends to 2π r_s as λ grows.",
          "increasing in λ as in S3, mean increment of the upper half of the λ below that of the lower half, "
          "and never above 2π r_s (2γ = 1); needs 3 λ",
          rules.check_detach_force_limit, notes.GENERIC),
    Claim("S5", "3.1", "The interval of heights in contact grows with λ: the film stays on the top "
                       "edges longer and detaches lower.",
          "detach z0 strictly decreasing and attach − detach z0 strictly increasing in λ",
          rules.check_detach_height, notes.GENERIC),
    Claim("S6", "3.1", "The maximum network drag is reached by the most cubic object.",
          "max Fn_z strictly increasing in λ", rules.check_max_network, notes.GENERIC),
    Claim("S7", "3.1", "The pressure drag is an order of magnitude smaller than the network drag and "
                       "acts in the same direction.",
          "per run max|Fp_z|/max|Fn_z| ≤ {order_of_magnitude} and same sign on ≥ {same_sign_fraction:.0%} of "
          "attached steps with |Fn_z| > {sign_floor:.0%} of its max", rules.check_pressure_small_same_sign,
          notes.GENERIC),
    Claim("S8", "3.1", "The pressure drag is smallest for the sphere; its maximum increases with λ.",
          "max Fp_z strictly increasing in λ", rules.check_max_pressure, notes.GENERIC),
    Claim("S9", "3.1", "Fp_z is negative after attachment, zero when the centre is level with the film, "
                       "positive up to detachment.",
          "Fp_z < 0 at the first attached step, > 0 at the last, |Fp_z(z0 = h/2)| ≤ {zero_at_mid:.0%} of max",
          rules.check_pressure_zero_mid, notes.GENERIC),
    Claim("S10", "3.1", "The film area is π r_c² before attachment, minimal when the centre is level "
                        "with the film and maximal just before detachment (fig. 2e).",
          "A(0) = π r_c² to {flat_area_rtol:g}; centre of the near-minimal region within {min_area_z} of h/2; "
          "largest area 1–{max_area_steps} steps before detachment", rules.check_area_course, notes.GENERIC),
    Claim("S11", "3.1", "The film stretches more before detachment as λ increases.",
          "max film area strictly increasing in λ", rules.check_stretch, notes.GENERIC),
    # 3.2
    Claim("O1", "3.2", "Flat, diagonal and rotated cubes falling centrally keep their orientation "
                       "(negligible torque).",
          "max_k |α_k(t) − α_k(0)| ≤ {keep_alpha:g} rad over each fall, and the run detaches",
          rules.check_named_stable, notes.SYMMETRY),
    Claim("O2", "3.2", "The network force just after attachment is largest for the diagonal cube.",
          "|Fn_z| after attachment largest for diagonal (vs flat, rotated and the sphere, when run)",
          rules.check_diagonal_attach, notes.ATTACH_ORIENTATION),
    Claim("O3", "3.2", "The attachment jump is shortest for the rotated cube (it engulfs only the apex).",
          "|Fn_z| after attachment smallest for rotated among the cubes", rules.check_rotated_attach,
          notes.ATTACH_ORIENTATION),
    Claim("O4", "3.2", "The downward network force reaches its minimum for the rotated cube (largest "
                       "cross-section).",
          "min Fn_z most negative for rotated", rules.check_rotated_most_negative, notes.FORCE),
    Claim("O5", "3.2", "Of the three, the rotated cube experiences the largest network drag.",
          "max Fn_z largest for rotated", rules.check_rotated_largest, notes.FORCE),
    Claim("O6", "3.2", "The pressure drag is nearly antisymmetric between attachment and detachment for "
                       "the rotated and diagonal cubes, not for the flat cube.",
          "antisymmetry residue of Fp_z about z0 = h/2 smaller for rotated and diagonal than for flat",
          rules.check_antisymmetry, notes.GENERIC),
    Claim("O7", "3.2", "Single-axis tilts α_2 = 0.1π and 0.4π are equivalent, as are 0.2π and 0.3π.",
          "|α_2,end(φ) − (π/2 − α_2,end(π/2 − φ))| ≤ {mirror_alpha} rad and detach z0 equal to {mirror_z}",
          rules.check_mirror_pairs, notes.GENERIC),
    Claim("O8", "3.2", "A cube tilted about one axis is turned to the flat orientation (fig. 6a).",
          "every finished single-axis tilt ends classified flat", rules.check_single_axis_flat, notes.GENERIC),
    Claim("O9", "3.2", "Over the (φ0, θ0) grid, named starts stay; all other starts are rotated "
                       "towards flat (fig. 6b).",
          "95 % Wilson interval of the fraction of off-named starts ending flat above {likely}, and every named "
          "start keeps its class", rules.check_grid_to_flat, notes.GENERIC),
    # 3.3
    Claim("P1", "3.3", "Off-centre objects move towards the nearest wall.",
          "r_xy at the end exceeds r_xy at the start for every position run", rules.check_drift_outward, notes.POSITION),
    Claim("P2", "3.3", "The sphere's outward drift is small and increases slightly with its initial r_xy.",
          "sphere Δr_xy (at a common height) positive and strictly increasing in r_xy/r_c",
          rules.check_sphere_drift, notes.POSITION),
    Claim("P3", "3.3", "Flat cubes drift more than the sphere, and more for λ = 10 than λ = 6.",
          "mean Δr_xy (over the starts all finished, else to a common height): sphere < flat λ=6 < "
          "flat λ=10 (those run)",
          rules.check_flat_vs_sphere, notes.POSITION),
    Claim("P4", "3.3", "A diagonal cube with slanted faces towards the wall drifts more than one with a "
                       "vertical face towards it.",
          "mean Δr_xy: diagonal_y > diagonal_x", rules.check_diagonal_faces, notes.POSITION),
    Claim("P5", "3.3", "The wall effect is strongest for a flat cube, weakest for the sphere or the "
                       "rotated cube.",
          "largest mean Δr_xy a flat cube, smallest the sphere or the rotated cube (≥ 3 objects)",
          rules.check_strongest_weakest, notes.POSITION),
    Claim("P6", "3.3", "Off-centre, the flat orientation is no longer stable: the film tilts the cube.",
          "every off-centre flat cube's N3 leaves the vertical by > {tilt_min} rad, its top leaning towards "
          "the nearest wall",
          rules.check_flat_tilts, notes.POSITION),
    # 4
    Claim("C1", "4", "Both the network and the pressure drag increase with λ.",
          "max Fn_z and max Fp_z both strictly increasing in λ", rules.check_drags_increase, notes.GENERIC),
    Claim("C2", "4", "Centrally, flat is the only stable orientation; diagonal and rotated are meta-stable.",
          "exact diagonal/rotated keep their class, and no finished off-named start (orientation, random) "
          "ends diagonal or rotated", rules.check_metastable, notes.SYMMETRY),
    Claim("C3", "4", "A cube falling centrally is highly likely to end in the flat orientation.",
          "random sweep: 95 % Wilson interval of the flat fraction above {likely}", rules.check_random_flat, notes.RANDOM),
    Claim("C4", "4", "Changing the bubble size (r_c, h) does not change the forces.",
          "max Fn_z of the same object and pose equal to {bubble_rtol:.0%} across tube sizes",
          rules.check_bubble_size, notes.GENERIC),
    Claim("C5", "4", "The realignment happens mostly as the film reaches the upper half of the cube, "
                     "before detachment.",
          "median share of each off-named run's rotation done with z0 < h/2 ≥ {late_fraction:.0%}",
          rules.check_realignment_late, notes.GENERIC),
    Claim("C6", "4", "Off-centre, the object is pushed towards the nearest wall and tipped.",
          "P1 and P6 both agree", rules.check_offcentre_wall, notes.POSITION),
)


def evaluate(res: Results, tol: Tolerances = TOLERANCES) -> List[Tuple[Claim, Finding]]:
    """Every claim's finding (verdict ``not run`` where its data is absent).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances, optional
        The thresholds.

    Returns
    -------
    list of (Claim, Finding)
        In the order of :data:`CLAIMS`.
    """
    out = []
    for claim in CLAIMS:
        try:
            finding = claim.check(res, tol)
        except NotRun as exc:
            finding = Finding(f"— ({exc})", "not run")
        out.append((claim, finding))
    return out
