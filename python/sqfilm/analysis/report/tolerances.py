"""The tolerances of the report's rules: how close is "close", how small is "smaller".

One frozen dataclass, so a rule never hides a number of its own and a reader can see every
judgement's threshold in one place. :data:`TOLERANCES` is what ``sqfilm report`` uses.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "TOLERANCES"]


@dataclass(frozen=True)
class Tolerances:
    """Thresholds of the claims' rules (lengths in r_s, angles in rad, fractions in [0, 1]).

    Parameters
    ----------
    attach_z : float
        Attachment "close to z0 = 6": abs(attach_z - 6) at most this; default 0.1.
    independent_spread : float
        "independent of lam": (max - min) / mean of abs(Fn_z) after attachment at most this; default
        0.2.
    order_of_magnitude : float
        "an order of magnitude smaller": max abs(Fp_z) / max abs(Fn_z) at most this; default 0.2.
    same_sign_fraction : float
        "same direction": Fp_z and Fn_z of one sign on at least this fraction of the attached steps
        where abs(Fn_z) exceeds ``sign_floor`` of its maximum (near the zero crossing the sign is
        noise); default 0.9.
    sign_floor : float
        The fraction of max abs(Fn_z) below which the sign is not compared (see same_sign_fraction);
        default 0.1.
    zero_at_mid : float
        The pressure drag vanishes at z0 = h/2: abs(Fp_z(h/2)) at most this fraction of max abs(Fp_z);
        default 0.02.
    min_area_z : float
        "minimum area when the centre is level with the film": the centre of the near-minimal region
        within this of h/2 (near-minimal: within ``near_min`` of the area's range above its
        minimum); default 0.15.
    near_min : float
        The near-minimal region of the area: within this fraction of its range above the minimum
        (see min_area_z); default 0.01.
    max_area_steps : int
        "maximum just before detachment": the largest area at most this many steps before it;
        default 3.
    flat_area_rtol : float
        The area before attachment equals pi r_c^2 to this relative accuracy; default 1e-3.
    keep_alpha : float
        "orientation does not change": max_k abs(alpha_k(t) - alpha_k(0)) over the fall at most this;
        default 1e-3.
    mirror_alpha : float
        Single-axis mirror pairs: abs(alpha_2,end(phi) - (pi/2 - alpha_2,end(pi/2 - phi))) and the
        difference of the detachment heights at most these; default 0.02.
    mirror_z : float
        Single-axis mirror pairs: the difference of the detachment heights at most this [r_s] (see
        mirror_alpha); default 0.02.
    likely : float
        "highly likely flat": the 95 % Wilson interval of the flat fraction lies above this; default
        0.5.
    tilt_min : float
        An off-centre flat cube "tilts": its N3 leaves the vertical by more than this; default 1e-2.
    late_fraction : float
        "mostly in the upper half": at least this fraction of a run's rotation happens with z0 <
        h/2; default 0.5.
    bubble_rtol : float
        Bubble size "does not affect the forces": max Fn_z equal to this relative tolerance; default
        0.05.
    detach_force_noise : float
        abs(Fn_z) one step before detachment, near the fold where the attached state ends (F grows
        like the square root of the distance to it), moves by up to 0.4 % between two runs whose
        equilibria agree to 6e-8 (a 1e-4 shift of the last attached height); "increases with
        lam" allows a decrease of at most this fraction between neighbouring lam; default 0.005.
    """

    attach_z: float = 0.1
    independent_spread: float = 0.2
    order_of_magnitude: float = 0.2
    same_sign_fraction: float = 0.9
    sign_floor: float = 0.1
    zero_at_mid: float = 0.02
    min_area_z: float = 0.15
    near_min: float = 0.01
    max_area_steps: int = 3
    flat_area_rtol: float = 1e-3
    keep_alpha: float = 1e-3
    mirror_alpha: float = 0.02
    mirror_z: float = 0.02
    likely: float = 0.5
    tilt_min: float = 1e-2
    late_fraction: float = 0.5
    bubble_rtol: float = 0.05
    detach_force_noise: float = 0.005


TOLERANCES = Tolerances()
