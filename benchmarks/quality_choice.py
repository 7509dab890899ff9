"""The quality report's "Choosing the defaults": fixed rules applied to the record, one function
per knob, each returning its lines and its choice.
"""

from __future__ import annotations

import statistics

from quality_record import (
    FILTER_TRY,
    METRIC_MAPS,
    at_cost,
    defaults_run,
    filtered_band_cost,
    find,
    grid_samples,
    metric,
    one,
    pass_cost,
    seed_mean_noise,
    seed_spread,
)
from toolkit import fmt, geomean, md_table, pct

from obscurances.settings import BANDS

ANGLE_SET_ROWS = 8  # rows of the joint angle table in the report
SSIM_TOL = 0.01  # a band's choice may not lose more SSIM than this against the current one


def versus(recs, est, pick, base=None, map_name="obscurance") -> dict:
    """``pick(rec)`` against ``base(rec)`` (default: the ``est`` centre), scene by scene: the
    geometric-mean MAE ratio, scenes better / worse beyond the seed spread of ``map_name``, the
    mean SSIM change and the median relative frame-time change."""
    base = base or (lambda rec: one(rec, "centre", center=est))
    ratios, dssim, dms, wins, losses = [], [], [], 0, 0
    for rec in recs:
        a, c = pick(rec), base(rec)
        if a is None or c is None:
            continue
        d = metric(a, "mae", map_name) - metric(c, "mae", map_name)
        spread = seed_spread(rec, est, "mae", map_name) or 0.0
        wins += d < -spread
        losses += d > spread
        ratios.append(metric(a, "mae", map_name) / metric(c, "mae", map_name))
        dssim.append(metric(a, "ssim", map_name) - metric(c, "ssim", map_name))
        if "frame_ms" in a and "frame_ms" in c:
            dms.append(a["frame_ms"] / c["frame_ms"] - 1.0)
    return {
        "n": len(ratios),
        "ratio": geomean(ratios),
        "wins": wins,
        "losses": losses,
        "dssim": statistics.mean(dssim) if dssim else None,
        "dms": statistics.median(dms) if dms else None,
    }


def _better(v: dict) -> bool:
    """An option replaces the current one when it is better beyond the noise on more than half
    of the scenes and better on the geometric mean."""
    return v["n"] > 0 and v["ratio"] is not None and v["ratio"] < 1.0 and 2 * v["wins"] > v["n"]


def _vs_cells(v: dict) -> list[str]:
    return [
        pct(None if v["ratio"] is None else v["ratio"] - 1.0),
        f"{v['wins']} / {v['losses']} of {v['n']}",
        "–" if v["dssim"] is None else f"{v['dssim']:+.3f}",
        pct(v["dms"]),
    ]


VS_HEADER = "MAE vs current | better / worse | SSIM change | ms change"


def band_curve(rec: dict, est: str, band: str, comb: str) -> tuple[dict | None, list]:
    """The filtered run of ``band`` and the unfiltered runs to hold it against, as
    (samples of that band, run): the ``filter`` study where the centre filters the band, else
    the centre and the grid (where the band is unfiltered) against the ``filter_band`` run."""
    centre = one(rec, "centre", center=est)
    if centre is None:
        return None, []
    if centre["bands"][band]["filter_radius"] > 0:
        curve = [(r["bands"][band]["samples"], r) for t, r in find(rec, "filter", center=est)]
        curve = [(n, r) for n, r in curve if r["bands"][band]["filter_radius"] == 0]
        return centre, sorted(curve, key=lambda x: x[0])
    filtered = one(rec, "filter_band", center=est, band=band)
    curve = [(centre["bands"][band]["samples"], centre)] + [
        (t["samples"], r) for t, r in find(rec, "grid", estimator=est, combine=comb)
    ]
    return filtered, sorted(curve, key=lambda x: x[0])


def band_equal_time(rec: dict, est: str, band: str, comb: str) -> dict | None:
    """Band MAE filtered against unfiltered at the same band cost (pass + filter ms):
    :func:`quality_record.at_cost` of the unfiltered band's runs, x its samples."""
    filtered, curve = band_curve(rec, est, band, comb)
    curve = [(n, r) for n, r in curve if "pass_ms" in r]
    if filtered is None or "pass_ms" not in filtered or len(curve) < 2:
        return None
    target = filtered_band_cost(filtered, band)
    eq = at_cost(
        curve, lambda r: pass_cost(r, band), target, lambda r: {"mae": metric(r, "mae", band)}
    )
    n_f = filtered["bands"][band]["samples"]
    same = [r for k, r in curve if k == n_f]
    icpt, slope = eq["fit"]
    return {
        "filtered": filtered,
        "mae_budget": eq["budget"]["mae"],
        "same": same[0] if same else None,
        "cost": target,
        "cost_unfiltered": float(icpt + slope * n_f),
    }


def alternative_versus(result: dict, label: str, map_names=("obscurance", "obscurance_rgb")):
    """The scenes where the ``--alternative`` ``label`` was measured, and it against the paper
    centre there (:func:`versus`) per map of ``map_names``."""
    recs = [r for r in result["scenes"] if one(r, "alternative", label=label)]
    est = result["meta"]["defaults"]["estimator"]

    def pick(rec):
        return one(rec, "alternative", label=label)

    def base(rec):
        return defaults_run(rec, result)

    return recs, {m: versus(recs, est, pick, base, map_name=m) for m in map_names}


def whole_set_lines(result: dict) -> list[str]:
    """The measured ``--alternative`` sets against the current ones, in the choice's terms:
    combined, colour-bleeding and band MAE, where the rules above judge band by band."""
    meta = result["meta"]
    out = []
    low_bias = [
        metric(defaults_run(rec, result), "bias", "low")
        for rec in result["scenes"]
        if defaults_run(rec, result)
    ]
    for alt in meta.get("alternatives", []):
        label = alt["label"]
        recs, vs = alternative_versus(result, label, ("obscurance", "obscurance_rgb", *BANDS))
        if not recs:
            continue
        v, vc, vb = vs["obscurance"], vs["obscurance_rgb"], {b: vs[b] for b in BANDS}
        out += [
            "",
            f"As a whole against `{label}` (`{alt['spec']}`, measured on every scene; table "
            f"under the summary): `{label}` has {pct(v['ratio'] - 1.0)} combined MAE "
            f"(better / worse on {v['wins']} / {v['losses']} of {v['n']}), "
            f"{pct(vc['ratio'] - 1.0)} on the colour-bleeding map ({vc['wins']} / "
            f"{vc['losses']}), and band MAE "
            + ", ".join(f"{b} {pct(vb[b]['ratio'] - 1.0)}" for b in BANDS)
            + ".",
        ]
        worse = [b for b in BANDS if vb[b]["ratio"] > 1.0 and 2 * vb[b]["losses"] > vb[b]["n"]]
        if v["ratio"] < 1.0 and worse and low_bias:
            out.append(
                f"It is closer combined while its {' and '.join(worse)} band(s) are further "
                "from their traced bands: its errors cancel in the product. The low band reads "
                f"too bright (mean bias {statistics.mean(low_bias):+.4f} with the current "
                "defaults; it misses occluders a screen-space method cannot see, see the height "
                "field column), and darker higher bands make up for part of that. The rules "
                "above judge the angles and sample counts on the combined map, the frame a user "
                "sees; a band's own error is shown beside it, not chosen on."
            )
        if 2 * v["wins"] > v["n"] and v["ratio"] < 1.0 and vc["losses"] <= vc["wins"]:
            out.append(
                f"On the combined maps, what a frame shows and what issues 4 and 6 measure, "
                f"`{label}` is the better set: lower MAE on most scenes beyond the noise, and "
                "the colour-bleeding map no worse on balance."
            )
    return out


def _estimator_choice(meta: dict, recs: list[dict]) -> tuple[list[str], str]:
    """The centres of the sweep estimators against each other: the lines, the estimator chosen."""
    est = meta["defaults"]["estimator"]
    bias = {
        e: statistics.mean(metric(one(rec, "centre", center=e), "bias") for rec in recs)
        for e in {est, *meta["sweep_estimators"]}
    }
    rows = [[f"`{est}` (current)", "–", "–", "–", "–", fmt(bias[est]), "–", "–", "–"]]
    choice, best_ratio, vc = est, 1.0, None
    for e in meta["sweep_estimators"]:
        if e == est:
            continue
        pick = lambda rec, e=e: one(rec, "centre", center=e)  # noqa: E731
        v = versus(recs, est, pick)
        vc = versus(recs, est, pick, map_name="obscurance_rgb")
        rows.append([f"`{e}`", *_vs_cells(v), fmt(bias[e]), *_vs_cells(vc)[:3]])
        if _better(v) and v["ratio"] < best_ratio:
            choice, best_ratio = e, v["ratio"]
    lines = [
        f"### Estimator: `{choice}`",
        "",
        "The centres (all other knobs at their defaults) against each other; mean bias over the "
        "scenes (positive: too bright). The grid below repeats the comparison at every sample "
        "count and combination mode.",
        "",
        *md_table(
            f"estimator | {VS_HEADER} | mean bias | rgb MAE vs current | better / worse | "
            "rgb SSIM change",
            rows,
        ),
        "",
        "The `hemisphere` estimator counts every sample that is not an accepted occluder as an "
        "open direction. Its samples are spread uniformly over a disk of the image, not over "
        "cosine-weighted directions: most of them land on P's own surface, while a nearby wall "
        "that fills much of the hemisphere covers only a sliver of the disk, so it reads too "
        "bright, and more samples do not change what it converges to. The `paper` estimator "
        "averages over the occluders found: not the hemisphere integral either, and its value "
        "changes with the sample count (a pixel that finds one occluder among many samples is "
        "as dark as one that finds many), so its sample count is a bias knob as well as a "
        "noise knob.",
        "",
    ]
    if {"hemisphere", "paper"} <= set(meta["sweep_estimators"]) and vc is not None:
        lines += [
            f"Measured: mean bias {bias['hemisphere']:+.4f} for `hemisphere`, "
            f"{bias['paper']:+.4f} for `paper`; the chosen estimator is `{choice}`"
            + (
                ", the same for the colour-bleeding map."
                if _better(vc) == (choice != est)
                else "; on the colour-bleeding map the comparison goes the other way, a trade-off."
            ),
            "",
        ]
    return lines, choice


def _combination_lines(meta: dict, scenes: list[dict], E: str) -> list[str]:
    """The grid's combination modes, each against its own reference's occlusion (it stays)."""
    d = meta["defaults"]
    comb_d = d["combine"]
    n_grid = grid_samples(meta)
    rows, norm = [], {}
    for comb in meta["combines"]:
        vals, ssim, wins = [], [], 0
        for rec in scenes:
            r = one(rec, "grid", estimator=E, combine=comb, samples=n_grid)
            occ = rec["reference"]["occlusion"][comb]["obscurance"]
            vals.append(metric(r) / occ)
            ssim.append(metric(r, "ssim"))
            per = {
                c: metric(one(rec, "grid", estimator=E, combine=c, samples=n_grid))
                / rec["reference"]["occlusion"][c]["obscurance"]
                for c in meta["combines"]
            }
            wins += min(per, key=per.get) == comb
        norm[comb] = geomean(vals)
        occs = [rec["reference"]["occlusion"][comb]["obscurance"] for rec in scenes]
        row = [f"`{comb}`" + (" (current)" if comb == comb_d else ""), fmt(statistics.mean(occs))]
        row += [fmt(norm[comb], 3), fmt(statistics.mean(ssim), 3), f"{wins} of {len(scenes)}"]
        rows.append(row)
    best_comb = min(norm, key=norm.get)
    lines = [
        f"### Combination: `{comb_d}` stays",
        "",
        f"Grid runs with estimator `{E}` at {n_grid} samples per band, on all "
        f"{len(scenes)} scenes. Each mode is compared with the traced bands combined "
        "the same way, and the modes' references differ in how much they are obscured, so the "
        "plain MAE favours the lightest mode; *relative MAE* divides it by the reference's mean "
        "occlusion (mean 1 − W). *best on*: scenes where the mode has the lowest relative MAE.",
        "",
        *md_table(["mode", "reference occlusion", "relative MAE", "SSIM", "best on"], rows),
        "",
        f"Lowest relative MAE: `{best_comb}`. The mode decides *what* is being approximated "
        "(the paper's aim, every band's detail kept, is what `product` does; `min` and `mean` "
        "let one band hide another), so it is not chosen on these numbers alone: it stays "
        f"`{comb_d}` unless the relative error of another mode is much lower on most scenes.",
        "",
    ]
    return lines


def _band_angle_lines(meta: dict, recs: list[dict], E: str) -> list[str]:
    """Each band's limit angle alone, the others at their defaults: band and combined MAE."""
    d = meta["defaults"]
    lines = [
        f"### Limit angle and samples per band (centre `{E}`)",
        "",
        "A band's map depends only on its own knobs. First each band's angle alone, the others "
        "at their defaults: the band's own MAE (against its traced band), then the combined "
        "MAE, against the current angle:",
        "",
    ]
    rows = []
    for b in BANDS:
        cur = d["bands"][b]["angle"]
        angles = sorted(
            {t["value"] for rec in recs for t, _ in find(rec, "angle", center=E, band=b)}
        )
        for a in angles:
            if a == cur:
                continue
            pick = lambda rec, a=a, b=b: one(rec, "angle", center=E, band=b, value=a)  # noqa: E731
            vb = versus(recs, E, pick, map_name=b)
            vo = versus(recs, E, pick)
            rows.append([b, f"{a:g}°", *_vs_cells(vb)[:3], *_vs_cells(vo)[:3]])
    lines += [
        *md_table(
            (
                "band | angle | band MAE vs current | better / worse | band SSIM change"
                " | combined MAE vs current | better / worse | combined SSIM change"
            ),
            rows,
            "ll" + "r" * 6,
        ),
        "",
    ]
    return lines


def _pick_set(E: str, angles):
    """``pick(rec)``: the angleset run of ``angles`` around the ``E`` centre."""
    return lambda rec: one(rec, "angleset", center=E, angles=list(angles))


def _scored_angle_sets(recs: list[dict], E: str, sets, cur_angles: list[float]) -> list[tuple]:
    """Every other angle set as (MAE ratio to the current, angles, :func:`versus`), lowest
    first."""
    scored = []
    for a in sets:
        if list(a) == cur_angles:
            continue
        v = versus(recs, E, _pick_set(E, a))
        if v["n"]:
            scored.append((v["ratio"], a, v))
    scored.sort(key=lambda x: x[0])
    return scored


def _angle_set_rows(recs: list[dict], E: str, scored: list[tuple], chosen) -> list[list[str]]:
    """The angle-set table's rows: combined, colour-bleeding and band MAE against the current."""
    rows = []
    for _ratio, a, v in scored:
        vc = versus(recs, E, _pick_set(E, a), map_name="obscurance_rgb")
        vb = {b: versus(recs, E, _pick_set(E, a), map_name=b) for b in BANDS}
        row = ["/".join(f"{x:g}°" for x in a) + (" **(chosen)**" if list(a) == chosen else "")]
        row += [*_vs_cells(v)[:3], pct(vc["ratio"] - 1.0)]
        row += [", ".join(f"{b} {pct(vb[b]['ratio'] - 1.0)}" for b in BANDS)]
        rows.append(row)
    return rows


def _angle_set_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], list[float]]:
    """The three limit angles together (the angleset study): the lines, the angles chosen."""
    d = meta["defaults"]
    lines: list[str] = []
    # The three angles together (the angleset study): judged on the combined map, since the
    # reference integrates the whole hemisphere and the bands make up for each other there.
    cur_angles = [float(d["bands"][b]["angle"]) for b in BANDS]
    sets = sorted({tuple(t["angles"]) for rec in recs for t, _ in find(rec, "angleset", center=E)})
    angle_choice = cur_angles
    if sets:
        scored = _scored_angle_sets(recs, E, sets, cur_angles)
        best = scored[0] if scored else None
        if best is not None and _better(best[2]):
            angle_choice = list(best[1])
        spreads = [
            (seed_spread(rec, E) or 0.0) / metric(one(rec, "centre", center=E)) for rec in recs
        ]
        rows = _angle_set_rows(recs, E, scored[:ANGLE_SET_ROWS], angle_choice)
        worst = scored[-1] if scored else None
        lines += [
            "Then the three angles together: every combination of "
            + ", ".join(
                f"{b} {'/'.join(f'{x:g}' for x in sorted({*meta['angle_sets'][b], cur_angles[i]}))}"
                for i, b in enumerate(BANDS)
            )
            + f" degrees ({len(sets)} sets), judged on the combined map, the frame a user sees. "
            "The reference integrates the whole hemisphere, so an angle decides how much of it "
            "a band sees, and in the product the bands make up for each other (the low band "
            "misses what screen space cannot see; wider nearer bands find part of that "
            "darkness), so the angles that bring each band closest to its own traced band (the "
            "table above) are not the ones that bring the frame closest. The lowest set "
            "replaces the current one when it is better on the geometric mean and beyond the "
            "seed spread on more than half of the scenes. The "
            f"{min(ANGLE_SET_ROWS, len(scored))} lowest of the {len(scored)} other sets, against "
            f"the current {'/'.join(f'{x:g}°' for x in cur_angles)} (median seed spread "
            f"{statistics.median(spreads):.1%} of the combined MAE):",
            "",
            *md_table(
                (
                    "low / mid / high | combined MAE vs current | better / worse | SSIM change"
                    " | rgb MAE vs current | band MAE vs current"
                ),
                rows,
                "l" + "r" * 5,
            ),
            "",
            (
                f"Chosen: {'/'.join(f'{x:g}°' for x in angle_choice)}"
                + (
                    " (the current angles: no set is better beyond the noise on most scenes)."
                    if angle_choice == cur_angles
                    else "."
                )
                + (
                    f" The farthest set, {'/'.join(f'{x:g}°' for x in worst[1])}, is "
                    f"{pct(worst[0] - 1.0)} off."
                    if worst is not None
                    else ""
                )
            ),
            "",
        ]
    return lines, angle_choice


def _seed_mean(E: str, b: str, n: int):
    """``pick(rec)``: the runs of band ``b`` at ``n`` samples (the samples study around the
    ``E`` centre) averaged over the seeds (errors), with the centre seed's times."""

    def pick(rec):
        runs = [r for _, r in find(rec, "samples", center=E, band=b, value=n)]
        if not runs:
            return None
        timed = next((r for r in runs if "frame_ms" in r), runs[0])
        mean = {
            m: {k: statistics.mean(r["metrics"][m][k] for r in runs) for k in ("mae", "ssim")}
            for m in METRIC_MAPS
        }
        return {**timed, "metrics": mean}

    return pick


def _band_count(recs: list[dict], E: str, b: str, cur_n: int, counts, tol_set: float) -> int:
    """Band ``b``'s sample count chosen: the best count better beyond the noise, else the
    cheapest within ``tol_set`` of the current MAE and SSIM_TOL of its SSIM, else the current."""
    current = _seed_mean(E, b, cur_n)
    better = None
    for n in counts:
        if n == cur_n:
            continue
        v = versus(recs, E, _seed_mean(E, b, n), current)
        if _better(v) and (better is None or v["ratio"] < better[1]):
            better = (n, v["ratio"])
    if better is not None:
        return better[0]
    cheaper = []
    for n in counts:
        if n >= cur_n:
            continue
        v = versus(recs, E, _seed_mean(E, b, n), current)
        if (
            v["ratio"] is not None
            and v["ratio"] - 1.0 <= tol_set
            and (v["dssim"] or 0.0) >= -SSIM_TOL
        ):
            cheaper.append(n)
    return min(cheaper) if cheaper else cur_n


def _band_count_rows(recs: list[dict], E: str, b: str, cur_n: int, counts, chosen: int) -> list:
    """Band ``b``'s rows of the samples table: each count against the current one."""
    current = _seed_mean(E, b, cur_n)
    rows = []
    for n in counts:
        pick = _seed_mean(E, b, n)
        v = versus(recs, E, pick, current)
        ms = [
            filtered_band_cost(pick(rec), b)
            for rec in recs
            if pick(rec) is not None and "pass_ms" in pick(rec)
        ]
        label = f"{n}" + (" (current)" if n == cur_n else "")
        if n == chosen:
            label = f"**{label}**"
        cells = ["–", "–", "–"] if n == cur_n else _vs_cells(v)[:3]
        rows.append([b, label, *cells, fmt(statistics.median(ms), 2) if ms else "–"])
    return rows


def _samples_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], dict[str, int]]:
    """Each band's sample count alone (the samples study): the lines, the counts chosen. Also
    judged on the combined map: with the paper's estimator the count moves the value as well as
    the noise (fewer samples can bring a band closer to its traced band while the frame moves
    away), so a band's own error would mislead here as well."""
    d = meta["defaults"]
    tol_set, n_seeds = seed_mean_noise(recs, E)
    counts_chosen: dict[str, int] = {}
    rows = []
    for b in BANDS:
        cur_n = int(d["bands"][b]["samples"])
        counts = sorted(
            {t["value"] for rec in recs for t, _ in find(rec, "samples", center=E, band=b)}
        )
        counts_chosen[b] = _band_count(recs, E, b, cur_n, counts, tol_set)
        rows += _band_count_rows(recs, E, b, cur_n, counts, counts_chosen[b])
    lines = [
        "Samples, one band at a time (the others at their defaults), on the combined map, each "
        f"count's error the mean over {n_seeds} seeds of the pattern: a count replaces the "
        "current one when it is better on the geometric mean and beyond the seed spread on more "
        "than half of the scenes; a cheaper count also does when its geometric-mean MAE is "
        "higher by no more than the noise of a difference of two such seed means (the standard "
        "deviation over the seeds of the centre's geometric mean times √(2 / "
        f"{n_seeds}): {tol_set:.1%}) and its SSIM at most {SSIM_TOL:g} lower: the frame gets "
        "cheaper only where its loss cannot be told from the choice of seed. *ms*: the band's "
        "pass + filter, fastest frame, median over the scenes.",
        "",
        *md_table(
            ["band", "samples", "combined MAE vs current", "better / worse", "SSIM change", "ms"],
            rows,
            "ll" + "r" * 4,
        ),
        "",
    ]
    return lines, counts_chosen


def _grid_samples_lines(meta: dict, recs: list[dict], E: str) -> list[str]:
    """Every band at each of the grid's sample counts: band MAE, SSIM, bias and cost."""
    d = meta["defaults"]
    comb_d = d["combine"]
    lines = [
        f"Samples per band at the default angles (the grid, estimator `{E}`, combination "
        f"`{comb_d}`; every band at the count): band MAE relative to the current count's "
        "(geometric mean), mean band SSIM and bias, and the band's pass + filter ms (fastest "
        "frame, median over the scenes):",
        "",
    ]
    rows = []
    for b in BANDS:
        cur = d["bands"][b]["samples"]
        counts = sorted({*meta["samples"], cur})
        for n in counts:
            pairs = []  # (run, centre) per scene where both were measured
            for rec in recs:
                c = one(rec, "centre", center=E)
                r = c if n == cur else one(rec, "grid", estimator=E, combine=comb_d, samples=n)
                pairs += [(r, c)] if r is not None and c is not None else []
            ratios = [metric(r, "mae", b) / metric(c, "mae", b) for r, c in pairs]
            ss, bs = ([metric(r, k, b) for r, _ in pairs] for k in ("ssim", "bias"))
            ms = [filtered_band_cost(r, b) for r, _ in pairs if "pass_ms" in r]
            row = [b, f"{n}" + (" (current)" if n == cur else ""), fmt(geomean(ratios), 3)]
            row += [
                fmt(statistics.mean(ss), 3) if ss else "–",
                fmt(statistics.mean(bs)) if bs else "–",
            ]
            rows.append([*row, fmt(statistics.median(ms), 2) if ms else "–"])
    lines += [
        *md_table(
            ["band", "samples", "band MAE rel.", "band SSIM", "band bias", "ms"], rows, "llrrrr"
        ),
        "",
    ]
    return lines


def _band_filter(recs: list[dict], E: str, b: str, comb: str, cur: int) -> tuple:
    """Band ``b`` filtered against unfiltered over the scenes (:func:`band_equal_time`): the
    radius tried, the MAE ratios at the same samples and within the same cost, the scenes
    better / worse beyond the seed spread, the scenes measured and the filter's relative cost."""
    same_r, eq_r, wins, losses, n = [], [], 0, 0, 0
    radius = cur
    costs = []
    for rec in recs:
        bt = band_equal_time(rec, E, b, comb)
        if bt is None:
            continue
        n += 1
        f_mae = metric(bt["filtered"], "mae", b)
        radius = bt["filtered"]["bands"][b]["filter_radius"]
        if bt["same"] is not None:
            same_r.append(f_mae / metric(bt["same"], "mae", b))
        eq_r.append(f_mae / bt["mae_budget"])
        spread = seed_spread(rec, E, "mae", b) or 0.0
        wins += f_mae < bt["mae_budget"] - spread
        losses += f_mae > bt["mae_budget"] + spread
        costs.append(bt["cost"] / bt["cost_unfiltered"] - 1.0)
    return radius, same_r, eq_r, wins, losses, n, costs


def _filter_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], dict[str, int]]:
    """Each band filtered against unfiltered within its cost: the lines, the radii chosen."""
    d = meta["defaults"]
    comb_d = d["combine"]
    radii: dict[str, int] = {}
    lines = [
        f"### Filter per band (centre `{E}`)",
        "",
        "Band MAE of the band filtered (the centre, or the band with radius "
        f"{FILTER_TRY} where the centre has it off) against the same band unfiltered: at the "
        "same samples, and the lowest MAE the unfiltered band reaches without costing more than "
        "the filtered one (pass + filter ms; the unfiltered cost fitted as a line in the band's "
        "samples, its MAE interpolated at the equal cost, or lower at fewer samples, since with "
        "some estimators more samples do not lower the error). A filter that is on stays on "
        "unless the unfiltered band beats it within its cost on more than half of the scenes "
        "beyond the seed spread. One that is off is not switched on by this table, since it "
        "makes the frame dearer: where it wins at equal cost, the row says what it would buy.",
        "",
    ]
    rows, options = [], []
    for b in BANDS:
        cur = d["bands"][b]["filter_radius"]
        radius, same_r, eq_r, wins, losses, n, costs = _band_filter(recs, E, b, comb_d, cur)
        if cur > 0:  # on unless the unfiltered band is better within its cost
            on = not (n > 0 and 2 * losses > n and (geomean(eq_r) or 1.0) > 1.0)
        else:  # an option only: it adds a filter's cost to the frame
            on = False
            if n > 0 and 2 * wins > n and (geomean(eq_r) or 1.0) < 1.0:
                options.append(
                    f"the {b} band's filter at radius {radius} lowers its MAE by "
                    f"{pct(geomean(eq_r) - 1.0)} against the best unfiltered band within the "
                    f"same cost (better on {wins} of {n} scenes), for "
                    f"{pct(statistics.median(costs))} of the band's cost"
                )
        radii[b] = radius if on else 0
        row = [b, f"{cur}", f"{radius}", pct(None if not same_r else geomean(same_r) - 1.0)]
        row += [pct(None if not eq_r else geomean(eq_r) - 1.0), f"{wins} / {losses} of {n}"]
        row += [pct(statistics.median(costs) if costs else None), f"**{radius if on else 0}**"]
        rows.append(row)
    lines += [
        *md_table(
            (
                "band | current radius | radius tried | band MAE vs unfiltered, same samples"
                " | vs best unfiltered within its cost | better / worse | band cost of the filter"
                " | chosen radius"
            ),
            rows,
        ),
        "",
        *(f"Option: {o}." for o in options),
        *([""] if options else []),
    ]
    return lines, radii


def _pattern_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], str]:
    """Each sample pattern against the current one: the lines, the pattern chosen."""
    d = meta["defaults"]
    rows, pat_choice, best_ratio = [], d["pattern"], 1.0
    for pat in meta["patterns"]:
        if pat == d["pattern"]:
            continue
        v = versus(recs, E, lambda rec, p=pat: one(rec, "pattern", center=E, value=p))
        rows.append([f"`{pat}`", *_vs_cells(v)])
        if _better(v) and v["ratio"] < best_ratio:
            pat_choice, best_ratio = pat, v["ratio"]
    lines = [
        f"### Sample pattern: `{pat_choice}` (centre `{E}`, current `{d['pattern']}`)",
        "",
        *md_table(f"pattern | {VS_HEADER}", rows),
        "",
    ]
    return lines, pat_choice


def _resolution_lines(multires: dict, E: str) -> list[str]:
    """Why the band resolutions stay: the multi-resolution verdict of estimator ``E``."""
    v4 = multires.get(E)
    lines = [
        "### Band resolutions stay",
        "",
        "Not a quality knob here but a speed one: the table of issue 4 above shows what the "
        "smaller bands cost in error"
        + (f" (the target holds on {v4[0]} of {v4[1]} scenes with `{E}`)." if v4 else "."),
        "",
    ]
    return lines


def _recommended_lines(chosen: dict, d: dict) -> list[str]:
    """The recommended set as the Python that writes it, and whether it is the paper centre."""
    bands_txt = []
    for b in BANDS:
        r = chosen["bands"][b]
        changed = [
            f"{k}={r[k]:g}" if isinstance(r[k], float) else f"{k}={r[k]}"
            for k in ("angle", "samples", "filter_radius")
        ]
        bands_txt.append(f"    {b}=dataclasses.replace(DEFAULT_{b.upper()}, {', '.join(changed)}),")
    lines = [
        "### The recommended set",
        "",
        "```python",
        "SSOSettings(",
        f'    estimator="{chosen["estimator"]}",',
        f'    combine="{chosen["combine"]}",',
        f'    pattern="{chosen["pattern"]}",',
        *bands_txt,
        ")",
        "```",
        "",
    ]
    same = (
        chosen["estimator"] == d["estimator"]
        and chosen["pattern"] == d["pattern"]
        and all(
            chosen["bands"][b][k] == d["bands"][b][k]
            for b in BANDS
            for k in ("angle", "samples", "filter_radius")
        )
    )
    lines.append(
        "These are the paper centre's settings: no measured change beats them beyond the noise."
        if same
        else "Where this differs from the paper centre, the rows above say why."
    )
    return lines


def choice_section(result: dict, multires: dict) -> tuple[list[str], dict]:
    """ "Choosing the defaults": each knob judged against the paper centre on the scenes with
    the sweeps; the lines and the recommended settings. ``multires``: per estimator, (scenes
    where the multi-resolution target holds, scenes) (:func:`multires_verdicts`)."""
    meta = result["meta"]
    d = meta["defaults"]
    recs = [r for r in result["scenes"] if r.get("sweeps")]
    if not recs:
        return [], None
    lines = [
        "## Choosing the defaults",
        "",
        "Each knob is judged against the paper centre on the scenes with the sweeps: the "
        "estimator, pattern, limit angles (the three together) and sample counts on the "
        "combined map, what a frame shows; a band's filter on that band's own map, the one it "
        "smooths. An option replaces the current value when its MAE is lower on the geometric "
        "mean over the scenes *and* lower beyond the seed spread on more than half of them; "
        "otherwise the current value stays, and where the two are within the noise the cheaper "
        "one is preferred. The "
        "*better / worse* columns count scenes beyond the spread. *ms change*: median over the "
        "scenes of the relative frame-time change (differences under about 15 % are noise). "
        "One-factor choices can interact; the recommended set is measured as a whole when the "
        "defaults in `settings/options.py` are changed and this script is run again (the tables "
        "above are then about it).",
        "",
    ]
    est_lines, choice = _estimator_choice(meta, recs)
    E = choice if choice in meta["sweep_estimators"] else d["estimator"]
    angle_lines, angles = _angle_set_choice(meta, recs, E)
    samples_lines, counts = _samples_choice(meta, recs, E)
    filter_lines, radii = _filter_choice(meta, recs, E)
    pattern_lines, pattern = _pattern_choice(meta, recs, E)
    chosen = {
        "bands": {
            b: {"angle": angles[i], "samples": counts[b], "filter_radius": radii[b]}
            for i, b in enumerate(BANDS)
        },
        "estimator": choice,
        "combine": d["combine"],
        "pattern": pattern,
    }
    return [
        *lines,
        *est_lines,
        *_combination_lines(meta, result["scenes"], E),
        *_band_angle_lines(meta, recs, E),
        *angle_lines,
        *samples_lines,
        *_grid_samples_lines(meta, recs, E),
        *filter_lines,
        *pattern_lines,
        *_resolution_lines(multires, E),
        *_recommended_lines(chosen, d),
        *whole_set_lines(result),
    ], chosen
