"""The tolerances of the report's rules: how close is "close", how small is "smaller".

One frozen dataclass, so a rule never hides a number of its own and a reader can see every
judgement's threshold in one place. :data:`TOLERANCES` is what ``sqfilm report`` uses.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "TOLERANCES"]


@dataclass(frozen=True)
class Tolerances:
    """Thresholds of the claims' rules (lengths in r_s, angles in rad, fractions in [0, 1])."""

    #: attachment "close to z0 = 6": |attach_z - 6| at most this
    attach_z: float = 0.1
    #: "independent of lam": (max - min) / mean of |Fn_z| after attachment at most this
    independent_spread: float = 0.2
    #: "an order of magnitude smaller": max|Fp_z| / max|Fn_z| at most this
    order_of_magnitude: float = 0.2
    #: "same direction": Fp_z and Fn_z of one sign on at least this fraction of the attached steps
    #: where |Fn_z| exceeds ``sign_floor`` of its maximum (near the zero crossing the sign is noise)
    same_sign_fraction: float = 0.9
    sign_floor: float = 0.1
    #: the pressure drag vanishes at z0 = h/2: |Fp_z(h/2)| at most this fraction of max|Fp_z|
    zero_at_mid: float = 0.02
    #: "minimum area when the centre is level with the film": the centre of the near-minimal region
    #: within this of h/2 (near-minimal: within ``near_min`` of the area's range above its minimum)
    min_area_z: float = 0.15
    near_min: float = 0.01
    #: "maximum just before detachment": the largest area at most this many steps before it
    max_area_steps: int = 3
    #: the area before attachment equals pi r_c^2 to this relative accuracy
    flat_area_rtol: float = 1e-3
    #: "orientation does not change": max_k |alpha_k(t) - alpha_k(0)| over the fall at most this
    keep_alpha: float = 1e-3
    #: single-axis mirror pairs: |alpha_2,end(phi) - (pi/2 - alpha_2,end(pi/2 - phi))| and the
    #: difference of the detachment heights at most these
    mirror_alpha: float = 0.02
    mirror_z: float = 0.02
    #: "highly likely flat": the 95 % Wilson interval of the flat fraction lies above this
    likely: float = 0.5
    #: an off-centre flat cube "tilts": its N3 leaves the vertical by more than this
    tilt_min: float = 1e-2
    #: "mostly in the upper half": at least this fraction of a run's rotation happens with z0 < h/2
    late_fraction: float = 0.5
    #: bubble size "does not affect the forces": max Fn_z equal to this relative tolerance
    bubble_rtol: float = 0.05


TOLERANCES = Tolerances()
