"""Campaign statistics: violation rate, paired risk ratio, separation quantiles, volumes.

Definitions (also in ``docs/campaigns.md``):

- violation rate ``p = k / n`` with the Wilson score 95% interval;
- risk ratio ``RR = k_avoid / k_unmitigated``, both counted on the same ``n`` runs (the
  ratio of the two violation rates). Its 95% interval is a paired percentile bootstrap:
  runs are resampled with replacement, each keeping its (avoid, unmitigated) pair, which
  is the same as drawing the counts of the four pair outcomes from a multinomial. The
  bootstrap is seeded from the campaign seed. Resamples with no unmitigated violation are
  left out and counted (``risk_ratio_bootstrap_undefined``).
- Against a non-cooperative intruder, the violations split into ``avoidable_violations``
  (an escape of :mod:`wingfield.metrics.avoidability` existed) and
  ``unavoidable_violations`` (none of that family did).
- With no unmitigated violation the risk ratio is undefined: ``risk_ratio`` and its
  interval are ``null``. With violations only unmitigated (``k_avoid = 0``) the ratio is 0
  and the bootstrap interval collapses to [0, 0], so the upper bound reported is instead
  the Wilson upper bound of the avoid rate divided by the unmitigated rate.
- a volume of radius ``r`` is breached in a run when the run's closest approach is below
  ``r``; each volume gets counts and rates with and without avoidance and its own risk
  ratio.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wingfield.campaign.spec import CampaignSpec

__all__ = ["QUANTILES", "paired_risk_ratio", "summarize", "wilson_interval"]

#: Quantiles of the minimum separation in the summary.
QUANTILES: tuple[float, ...] = (0.001, 0.01, 0.05, 0.1, 0.5, 0.9)
_Z95 = 1.959963984540054
_BOOTSTRAP_STREAM = 2**31 - 1


def wilson_interval(successes: int, trials: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Examples
    --------
    >>> low, high = wilson_interval(0, 100)
    >>> low, round(high, 4)
    (0.0, 0.037)
    """
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return (low, high)


def paired_risk_ratio(
    avoid: NDArray[np.bool_], plain: NDArray[np.bool_], samples: int, seed: int
) -> dict[str, Any]:
    """Risk ratio of paired outcomes with a bootstrap 95% interval.

    Parameters
    ----------
    avoid, plain : ndarray of bool, shape (n,)
        Violation of each run with avoidance and unmitigated.
    samples : int
        Bootstrap resamples.
    seed : int

    Returns
    -------
    dict
        ``risk_ratio``, ``risk_ratio_95`` ([low, high] or ``None``),
        ``risk_ratio_bootstrap_undefined`` (resamples left out).

    Examples
    --------
    >>> avoid = np.array([True] + [False] * 99)
    >>> plain = np.array([True] * 10 + [False] * 90)
    >>> result = paired_risk_ratio(avoid, plain, 500, 1)
    >>> result["risk_ratio"]
    0.1
    >>> low, high = result["risk_ratio_95"]
    >>> bool(0.0 <= low < 0.1 < high)
    True
    """
    n = int(avoid.size)
    k_avoid = int(np.count_nonzero(avoid))
    k_plain = int(np.count_nonzero(plain))
    if k_plain == 0:
        return {"risk_ratio": None, "risk_ratio_95": None, "risk_ratio_bootstrap_undefined": 0}
    counts = np.array(
        [
            np.count_nonzero(avoid & plain),
            np.count_nonzero(avoid & ~plain),
            np.count_nonzero(~avoid & plain),
            np.count_nonzero(~avoid & ~plain),
        ]
    )
    rng = np.random.Generator(
        np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(_BOOTSTRAP_STREAM,)))
    )
    draws = rng.multinomial(n, counts / n, size=samples)
    numerator = draws[:, 0] + draws[:, 1]
    denominator = draws[:, 0] + draws[:, 2]
    defined = denominator > 0
    ratios = numerator[defined] / denominator[defined]
    ratio = k_avoid / k_plain
    if k_avoid == 0:
        upper = wilson_interval(0, n)[1] / (k_plain / n)
        interval = [0.0, float(upper)]
    elif ratios.size:
        interval = [float(np.quantile(ratios, 0.025)), float(np.quantile(ratios, 0.975))]
    else:  # pragma: no cover - k_plain > 0 makes most resamples defined
        interval = None
    return {
        "risk_ratio": ratio,
        "risk_ratio_95": interval,
        "risk_ratio_bootstrap_undefined": int(np.count_nonzero(~defined)),
    }


def _quantiles(values: NDArray[np.float64]) -> dict[str, float]:
    return {f"q{q:g}": float(np.quantile(values, q)) for q in QUANTILES}


def summarize(spec: CampaignSpec, runs: dict[str, NDArray[Any]]) -> dict[str, Any]:
    """The statistics of a campaign's completed runs.

    Parameters
    ----------
    spec : CampaignSpec
    runs : dict of str to ndarray
        Columns as read by :func:`wingfield.campaign.results.read_runs`.

    Returns
    -------
    dict
        JSON-ready (no NaN or infinity).
    """
    completed = int(runs["run_id"].size) if runs else 0
    result: dict[str, Any] = {"name": spec.name, "runs": spec.runs, "completed": completed}
    if completed == 0:
        return result
    avoid = runs["violated"].astype(bool)
    plain = runs["unmitigated_violated"].astype(bool)
    k_avoid = int(np.count_nonzero(avoid))
    k_plain = int(np.count_nonzero(plain))
    separation = runs["min_separation_m"].astype(np.float64)
    plain_separation = runs["unmitigated_min_separation_m"].astype(np.float64)
    result.update(
        {
            "protected_radius_m": spec.encounter.protected_radius,
            "violations": k_avoid,
            "violation_rate": k_avoid / completed,
            "violation_rate_95": list(wilson_interval(k_avoid, completed)),
            "unmitigated_violations": k_plain,
            "unmitigated_violation_rate": k_plain / completed,
            "unmitigated_violation_rate_95": list(wilson_interval(k_plain, completed)),
        }
    )
    result.update(paired_risk_ratio(avoid, plain, spec.bootstrap_samples, spec.seed))
    if "avoidable" in runs:
        avoidable = runs["avoidable"].astype(bool)
        result["avoidable_violations"] = int(np.count_nonzero(avoid & avoidable))
        result["unavoidable_violations"] = int(np.count_nonzero(avoid & ~avoidable))
    result["min_separation_m"] = {"min": float(np.min(separation)), **_quantiles(separation)}
    result["unmitigated_min_separation_m"] = {
        "min": float(np.min(plain_separation)),
        **_quantiles(plain_separation),
    }
    reached = runs["reached"].astype(bool)
    result["reached"] = int(np.count_nonzero(reached))
    result["unmitigated_reached"] = int(np.count_nonzero(runs["unmitigated_reached"]))
    result["mean_extra_path_m"] = float(np.mean(runs["extra_path_m"]))
    result["max_bank_deg"] = float(np.max(runs["max_bank_deg"]))
    result["mean_bank_reversals"] = float(np.mean(runs["bank_reversals"]))
    volumes = {}
    for name, radius in spec.volumes:
        breached = separation < radius
        plain_breached = plain_separation < radius
        entry = {
            "radius_m": radius,
            "count": int(np.count_nonzero(breached)),
            "rate": float(np.mean(breached)),
            "unmitigated_count": int(np.count_nonzero(plain_breached)),
            "unmitigated_rate": float(np.mean(plain_breached)),
        }
        ratio = paired_risk_ratio(breached, plain_breached, spec.bootstrap_samples, spec.seed)
        entry["risk_ratio"] = ratio["risk_ratio"]
        entry["risk_ratio_95"] = ratio["risk_ratio_95"]
        volumes[name] = entry
    result["volumes"] = volumes
    return result
