"""The seeds a question needs: how many seed pairs a paired t-test needs to resolve a difference of the observed
size, given the observed spread of the paired differences (a researcher planning a grid asks this first).

The power is statsmodels' `TTestPower` (the one-sample t-test on the paired differences, through the noncentral
t distribution); statsmodels is in requirements.lock already (rliable -> arch -> statsmodels)."""

from __future__ import annotations

import math

from statsmodels.stats.power import TTestPower

ALPHA = 0.05  # two-sided level of the paired t-test
POWER = 0.8  # probability of p < ALPHA when the true difference is the observed one


def pairs_for_power(effect: float, alpha: float = ALPHA, power: float = POWER) -> int:
    """The fewest seed pairs n (at least 2, a t-test's least) whose two-sided paired t-test at level `alpha`
    gives p < alpha with probability at least `power` when the true paired differences have mean / sd = `effect`
    (Cohen's d_z). E.g. effect 0.5 -> 34, 0.8 -> 15 (G*Power's matched-pairs t-test, alpha 0.05, power 0.8).
    An effect of 0 or not finite has no such n: ValueError."""
    if not math.isfinite(effect) or effect == 0:
        raise ValueError(f"no number of pairs resolves an effect of {effect}")
    test = TTestPower()

    def reaches(n: int) -> bool:
        return test.power(effect_size=abs(effect), nobs=n, alpha=alpha, alternative="two-sided") >= power

    high = 2
    while not reaches(high):  # power grows with n: double until it is reached, then bisect
        high *= 2
    low = high // 2  # does not reach (or is below 2)
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (low, mid) if reaches(mid) else (mid, high)
    return high


def seed_pairs_needed(mean_diff: float, sd_diff: float, pairs: int) -> int | None:
    """`pairs_for_power` of the observed effect mean_diff / sd_diff (sd with ddof=1); None where it is undefined:
    fewer than 2 pairs, no spread (every difference the same) or no difference."""
    if pairs < 2 or not sd_diff > 0 or mean_diff == 0 or math.isnan(mean_diff):
        return None
    return pairs_for_power(mean_diff / sd_diff)
