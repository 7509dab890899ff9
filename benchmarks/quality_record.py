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


def filtered_band_cost(run: dict, band: str) -> float:
    """A band's pass and its filter's, for cost comparisons (:func:`pass_cost`)."""
    return pass_cost(run, band) + pass_cost(run, f"{band}_filter")


def grid_samples(meta: dict) -> int:
    """The grid's sample count nearest the defaults' (the low band's), the grid's stand-in for
    them."""
    return min(meta["samples"], key=lambda n: abs(n - meta["defaults"]["bands"]["low"]["samples"]))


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


def at_cost(curve: list[tuple[float, dict]], cost, target: float, values) -> dict:
    """The unfiltered frames of ``curve`` ((x, run) by x: a sample count or its multiplier) read
    at the cost ``target``: ``cost(run)`` fitted as a line in x (a pass costs a fixed part plus
    a part per sample), x* where that line reaches ``target`` (the largest x measured where the
    slope is not positive), the metrics ``values(run)`` (a dict with "mae") interpolated
    piecewise linearly at x* clipped to the measured range (which favours the unfiltered), and
    the *budget*: those, or the measured run at x ≤ x* with the lowest MAE where that is lower
    (more samples may raise the error), with its ``multiplier``. The rule of every equal-time
    comparison of the report (filter, band filter, accumulation)."""
    x = np.array([c[0] for c in curve], float)
    slope, icpt = np.polyfit(x, np.array([cost(r) for _, r in curve], float), 1)
    x_star = (target - icpt) / slope if slope > 0 else float(x[-1])
    x_eval = float(np.clip(x_star, x[0], x[-1]))
    vals = [values(r) for _, r in curve]
    interp = {k: float(np.interp(x_eval, x, [v[k] for v in vals])) for k in vals[0]}
    best_x, best = min(
        ((k, v) for k, v in zip(x, vals, strict=True) if k <= x_eval), key=lambda kv: kv[1]["mae"]
    )
    if interp["mae"] < best["mae"]:
        budget = {**interp, "multiplier": x_eval}
    else:
        budget = {**best, "multiplier": float(best_x)}
    return {
        "x": float(x_star),
        "x_used": x_eval,
        "beyond": bool(x_star > x[-1]),
        "fit": [float(icpt), float(slope)],
        "interp": interp,
        "budget": budget,
    }


def multiplier_text(eq: dict) -> str:
    """An equal-time comparison's m for a table: "< 1" where the filtered frame costs less than
    the unfiltered one at its own samples (timing noise), "≥" where m* is beyond the runs."""
    if eq["multiplier"] < 1.0:
        return "< 1 (timing noise)"
    return ("≥ " if eq["beyond"] else "") + f"{eq['multiplier']:.2f}"


def equal_time(rec: dict, center: str, map_name: str = "obscurance") -> dict | None:
    """The unfiltered error at the filtered centre's band cost (:func:`at_cost` of the filter
    study's runs, x the sample multiplier m)."""
    on = one(rec, "filter", center=center, value="on")
    unf = sorted(
        ((t["value"], r) for t, r in find(rec, "filter", center=center) if t["value"] != "on"),
        key=lambda x: x[0],
    )
    if on is None or len(unf) < 2 or "band_ms" not in on:
        return None

    def values(run: dict) -> dict:
        return {k: run["metrics"][map_name][k] for k in ("mae", "ssim", "rmse")}

    eq = at_cost(unf, band_cost, band_cost(on), values)
    return {
        "filtered": on,
        "same_samples": unf[0][1] if unf[0][0] == 1.0 else None,
        "multiplier": eq["x"],
        "multiplier_used": eq["x_used"],
        "beyond": eq["beyond"],
        "fit": eq["fit"],
        **eq["interp"],
        "budget": eq["budget"],
    }
