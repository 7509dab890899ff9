"""Reading the quality record (benchmarks/quality.py's JSON): a scene's runs by study, their
metrics and costs, the seed spread and the filter's equal-time comparison.
"""

from __future__ import annotations

import math
import statistics

import numpy as np
from toolkit import geomean

METRIC_MAPS = ("low", "mid", "high", "obscurance", "obscurance_rgb")
FILTER_TRY = 2  # filter radius tried on a band whose default is off (2 cancels the 4x4 tile)


def find(rec: dict, study: str, **match) -> list[dict]:
    """Runs of ``rec`` tagged with ``study`` whose tag has every key=value of ``match``."""
    out = []
    for run in rec["runs"]:
        for tag in run["studies"]:
            if tag["study"] == study and all(tag.get(k) == v for k, v in match.items()):
                out.append((tag, run))
                break
    return out


def one(rec: dict, study: str, **match) -> dict | None:
    hits = find(rec, study, **match)
    return hits[0][1] if hits else None


def band_cost(run: dict) -> float:
    """The band and filter passes' ms of a run for cost comparisons: the fastest timed frame's
    (the machine is shared, and other load only ever adds time), the median where older
    records have no minimum."""
    return run.get("band_ms_min", run["band_ms"])


def pass_cost(run: dict, name: str) -> float:
    """One pass's ms for cost comparisons (its fastest timed frame; see :func:`band_cost`)."""
    return run.get("pass_ms_min", run["pass_ms"]).get(name, 0.0)


def metric(run: dict | None, name: str = "mae", map_name: str = "obscurance") -> float | None:
    if run is None:
        return None
    return run["metrics"][map_name][name]


def defaults_run(rec: dict, result: dict) -> dict | None:
    """The run of the paper centre (the centre whose estimator is the default's)."""
    return one(rec, "centre", center=result["meta"]["defaults"]["estimator"])


def seed_mean_noise(recs: list[dict], center: str) -> tuple[float, int]:
    """The noise of a difference between two seed means of the geometric-mean combined MAE:
    the standard deviation over the centre's seeds of that geometric mean, relative to its mean,
    times √(2 / n) for two means of n seeds each; and n. (0, 1) without seed runs."""
    per_seed: dict[int, list[float]] = {}
    for rec in recs:
        for tag, run in find(rec, "seed", center=center):
            per_seed.setdefault(tag["value"], []).append(metric(run))
    means = [geomean(v) for v in per_seed.values() if len(v) == len(recs)]
    if len(means) < 2:
        return 0.0, 1
    sigma = statistics.stdev(means) / statistics.mean(means)
    return sigma * math.sqrt(2.0 / len(means)), len(means)


def seed_spread(rec: dict, center: str, name: str = "mae", map_name: str = "obscurance"):
    vals = [metric(r, name, map_name) for _, r in find(rec, "seed", center=center)]
    return (max(vals) - min(vals)) if len(vals) > 1 else None


def equal_time(rec: dict, center: str, map_name: str = "obscurance") -> dict | None:
    """The unfiltered error at the filtered centre's band cost.

    The band+filter cost of the unfiltered runs is fitted as a line in the sample multiplier m
    (a pass costs a fixed part plus a part per sample); m* = where that line reaches the filtered
    centre's cost, and the unfiltered metrics are interpolated piecewise linearly in m. Where m*
    is beyond the largest multiplier measured, that one is used (which favours the unfiltered)."""
    on = one(rec, "filter", center=center, value="on")
    unf = sorted(
        ((t["value"], r) for t, r in find(rec, "filter", center=center) if t["value"] != "on"),
        key=lambda x: x[0],
    )
    if on is None or len(unf) < 2 or "band_ms" not in on:
        return None
    m = np.array([u[0] for u in unf], float)
    cost = np.array([band_cost(u[1]) for u in unf], float)
    slope, icpt = np.polyfit(m, cost, 1)
    target = band_cost(on)
    m_star = (target - icpt) / slope if slope > 0 else float(m[-1])
    beyond = m_star > m[-1]
    m_eval = float(np.clip(m_star, m[0], m[-1]))

    def at(name):
        return float(np.interp(m_eval, m, [u[1]["metrics"][map_name][name] for u in unf]))

    same = unf[0][1] if unf[0][0] == 1.0 else None
    # The unfiltered frame may also spend less than the budget: the best run within it.
    within = [(k, r) for k, r in unf if k <= m_eval] or unf[:1]
    best_m, best = min(within, key=lambda x: x[1]["metrics"][map_name]["mae"])
    interp = {"mae": at("mae"), "ssim": at("ssim"), "rmse": at("rmse")}
    if interp["mae"] < best["metrics"][map_name]["mae"]:
        budget = {**interp, "multiplier": m_eval}
    else:
        budget = {k: best["metrics"][map_name][k] for k in ("mae", "ssim", "rmse")}
        budget["multiplier"] = float(best_m)
    return {
        "filtered": on,
        "same_samples": same,
        "multiplier": float(m_star),
        "multiplier_used": m_eval,
        "beyond": bool(beyond),
        "fit": [float(icpt), float(slope)],
        **interp,
        "budget": budget,
    }
