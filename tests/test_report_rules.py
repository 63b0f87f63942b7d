"""The report's monotonicity rule for a measure with a known noise: |Fn_z| one step before
detachment (claims S3, S4) sits next to the fold where the attached state ends, and two runs whose
equilibria agree to 6e-8 give values 0.4 % apart; "increases with lam" allows a fall between
neighbouring lam within that noise (Tolerances.detach_force_noise), and no more."""

from sqfilm.analysis.report import rules
from sqfilm.analysis.report.tolerances import TOLERANCES


def test_increasing_within_the_noise_allows_what_the_noise_does_and_no_more():
    noise = TOLERANCES.detach_force_noise
    # The shape study's values on the current core: lam = 18 -> 20 falls by 0.19 %.
    measured = [2.243, 3.725, 4.401, 4.659, 4.886, 5.140, 5.267, 5.311, 5.445, 5.434]
    assert rules._increasing_within(measured, noise)
    assert not rules._increasing(measured)  # the strict rule would call it a difference
    # A fall of twice the noise is a real decrease; a flat or falling run of values is no increase.
    assert not rules._increasing_within(measured[:-1] + [5.445 * (1 - 2 * noise)], noise)
    assert not rules._increasing_within([5.0, 5.0, 5.0], noise)
    assert not rules._increasing_within([5.4, 5.39], noise)
