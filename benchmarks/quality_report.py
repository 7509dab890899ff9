"""The quality report (docs/quality.md), its plots and its verdicts file, written from the
record: one function per section, each of its own data.
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import quality_temporal_report
from common import FILTER_MIN_GAIN, MULTIRES_MAX_LOSS, ms_text
from quality_choice import alternative_versus, choice_section, versus
from quality_record import (
    METRIC_MAPS,
    band_cost,
    defaults_run,
    equal_time,
    filtered_band_cost,
    find,
    grid_samples,
    metric,
    multiplier_text,
    one,
    seed_spread,
)
from toolkit import (
    figure,
    fmt,
    geomean,
    mae_ssim,
    md_table,
    pct,
    read_section,
    save_figure,
    write_json,
)

from obscurances.settings import BANDS

SUMMARY_NAME = Path("bench") / "quality_verdicts.json"  # what docs/performance.md quotes


def plot_scene(record: dict, img_dir: Path) -> Path:
    fig = figure(11, 4)
    ax_n, ax_t = fig.subplots(1, 2)
    styles = {"product": "-", "min": "--", "mean": ":"}
    colors = {"paper": "tab:blue", "hemisphere": "tab:orange"}
    groups: dict[tuple[str, str], list[dict]] = {}
    for tag, run in find(record, "grid"):
        groups.setdefault((tag["estimator"], tag["combine"]), []).append((tag["samples"], run))
    for (est, comb), runs in groups.items():
        runs = sorted(runs, key=lambda r: r[0])
        x = [n for n, _ in runs]
        t = [r.get("frame_ms", math.nan) for _, r in runs]
        y = [r["metrics"]["obscurance"]["mae"] for _, r in runs]
        kw = {"color": colors.get(est), "linestyle": styles.get(comb, "-"), "marker": "o"}
        ax_n.plot(x, y, label=f"{est}, {comb}", **kw)
        ax_t.plot(t, y, label=f"{est}, {comb}", **kw)
    for ax in (ax_n, ax_t):
        hf = record.get("heightfield")
        if hf:
            mae = hf["metrics"]["obscurance"]["mae"]
            ax.axhline(mae, color="black", linewidth=0.8, linestyle="-.", label="height field")
        ax.set_ylabel("MAE of the combined obscurance")
        ax.grid(True, alpha=0.3)
    ax_n.set_xscale("log", base=2)
    ax_n.set_xlabel("samples per pixel per band")
    ax_t.set_xlabel("frame time, ms (median)")
    ax_n.set_title(f"{record['scene']}: error vs samples")
    ax_t.set_title(f"{record['scene']}: error vs time")
    ax_t.legend(fontsize=8)
    return save_figure(fig, img_dir / f"quality_{record['scene']}_error.png")


def plot_sweeps(result: dict, center: str, img_dir: Path) -> Path | None:
    """Per band: that band's MAE against its limit angle, relative to its default angle; and the
    filter: combined MAE against band cost, unfiltered curve and filtered point, per scene."""
    recs = [r for r in result["scenes"] if r.get("sweeps")]
    if not recs:
        return None
    fig = figure(15, 3.8)
    axes = fig.subplots(1, 4)
    cmap = __import__("matplotlib").colormaps["tab10"]
    dflt = result["meta"]["defaults"]["bands"]
    for i, rec in enumerate(recs):
        col = cmap(i % 10)
        for ax, b in zip(axes[:3], BANDS, strict=True):
            pts = sorted((t["value"], r) for t, r in find(rec, "angle", center=center, band=b))
            ref = [metric(r, "mae", b) for a, r in pts if a == dflt[b]["angle"]]
            if not pts or not ref:
                continue
            rel = [metric(r, "mae", b) / ref[0] for _, r in pts]
            ax.plot([a for a, _ in pts], rel, marker="o", color=col, label=rec["scene"])
        eq = equal_time(rec, center)
        if eq:
            unf = sorted(
                (t["value"], r) for t, r in find(rec, "filter", center=center) if t["value"] != "on"
            )
            base = eq["filtered"]
            x = [band_cost(r) / band_cost(base) for _, r in unf]
            y = [metric(r) / metric(base) for _, r in unf]
            axes[3].plot(x, y, marker="o", color=col, label=rec["scene"])
            axes[3].plot([1.0], [1.0], marker="*", markersize=14, color=col)
    for ax, b in zip(axes[:3], BANDS, strict=True):
        ax.axvline(dflt[b]["angle"], color="gray", linewidth=0.8)
        ax.set_title(f"{b} band: MAE vs limit angle")
        ax.set_xlabel("limit angle, degrees")
        ax.set_ylabel(f"{b} MAE / at the default angle")
        ax.grid(True, alpha=0.3)
    axes[3].set_title("filters off, samples x m (lines) vs on (stars)")
    axes[3].set_xlabel("band + filter ms / filtered defaults'")
    axes[3].set_ylabel("combined MAE / filtered defaults'")
    axes[3].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    return save_figure(fig, img_dir / f"quality_sweeps_{center}.png")


# ----------------------------------------------------------------------------------------------
# Report
# ----------------------------------------------------------------------------------------------
def defaults_text(d: dict) -> list[str]:
    lines = [
        "The package's default is the horizon estimator, chosen in \"Estimators against both "
        "references\" above; this report tunes the paper's estimator around its centre, the "
        "f9b8da4 default (`--preset paper` with the bands at 1/4, 1/2, 1 and filtered 3, 2, 0): "
        f"estimator `{d['estimator']}`, combination `{d['combine']}`, "
        f"pattern `{d['pattern']}`, seed {d['seed']}.",
        "",
    ]
    rows = [
        [b, f"{k['angle']:g}°", k["samples"], f"1/{k['resolution']}", k["filter_radius"],
         f"{k['dmax']:g}"]
        for b, k in ((b, d["bands"][b]) for b in BANDS)
    ]  # fmt: skip
    return lines + md_table(
        ["band", "limit angle", "samples", "resolution", "filter radius", "d_max (× diagonal)"],
        rows,
    )


def summary_section(result: dict) -> list[str]:
    d = result["meta"]["defaults"]
    lines = [
        "## The paper centre against the reference",
        "",
        f"Combined maps (`obscurance`, and `obscurance_rgb` with colour bleeding) of the defaults "
        f"above. *Seed spread*: max − min MAE over the centre and seeds "
        f"{', '.join(str(s) for s in result['meta']['seeds'])} of the sample pattern, the noise "
        "floor of every difference in this report (scenes without the sweeps have none). "
        "*Reference noise*: the reference's own RMSE. *Height field*: MAE of a perfect "
        "screen-space method (rays against the depth buffer) against the scene reference.",
        "",
    ]
    rows = []
    for rec in result["scenes"]:
        r = defaults_run(rec, result)
        if r is None:  # a scene without sweeps: the grid run with the defaults' knobs, if any
            continue
        o, c = r["metrics"]["obscurance"], r["metrics"]["obscurance_rgb"]
        hf = rec.get("heightfield", {}).get("metrics", {}).get("obscurance", {})
        row = [rec["scene"], fmt(o["mae"]), fmt(o["rmse"]), fmt(o["ssim"], 3), f"{o['bias']:+.4f}"]
        row += [fmt(c["mae"]), fmt(c["ssim"], 3), ms_text(r)]
        row += [fmt(seed_spread(rec, d["estimator"]))]
        row += [fmt(rec["reference"].get("noise_rmse", {}).get("obscurance")), fmt(hf.get("mae"))]
        rows.append(row)
    lines += md_table(
        (
            "scene | MAE | RMSE | SSIM | bias | rgb MAE | rgb SSIM | ms | seed spread"
            " | ref. noise | height field MAE"
        ),
        rows,
    )
    return lines


def alternatives_section(result: dict) -> list[str]:
    """Each ``--alternative`` set against the paper centre, scene by scene."""
    meta = result["meta"]
    lines = []
    for alt in meta.get("alternatives", []):
        label = alt["label"]
        rows = []
        for rec in result["scenes"]:
            a, c = one(rec, "alternative", label=label), defaults_run(rec, result)
            if a is None or c is None:
                continue

            def rel(run, m, k="mae", c=c):
                return pct(metric(run, k, m) / metric(c, k, m) - 1.0)

            rows.append(
                [
                    rec["scene"],
                    f"{fmt(metric(a))} ({rel(a, 'obscurance')})",
                    f"{fmt(metric(a, 'mae', 'obscurance_rgb'))} ({rel(a, 'obscurance_rgb')})",
                    f"{fmt(metric(a, 'ssim'), 3)} / {fmt(metric(c, 'ssim'), 3)}",
                    f"{fmt(metric(a, 'ssim', 'obscurance_rgb'), 3)} / "
                    f"{fmt(metric(c, 'ssim', 'obscurance_rgb'), 3)}",
                    f"{metric(a, 'bias'):+.4f} / {metric(c, 'bias'):+.4f}",
                    ", ".join(f"{b} {rel(a, b)}" for b in BANDS),
                    f"{ms_text(a)} / {ms_text(c)}",
                ]
            )
        if not rows:
            continue
        _, vs = alternative_versus(result, label)
        v, vc = vs["obscurance"], vs["obscurance_rgb"]
        lines += [
            "",
            f"**Alternative `{label}`** (the defaults with `{alt['spec']}`) against the current "
            f"defaults: combined MAE {pct(v['ratio'] - 1.0)} (geometric mean), better / worse "
            f"beyond the seed spread on {v['wins']} / {v['losses']} of {v['n']} scenes; colour "
            f"bleeding map {pct(vc['ratio'] - 1.0)}, {vc['wins']} / {vc['losses']}. Per scene, "
            "the alternative's value (its change) or alternative / current:",
            "",
            *md_table(
                "scene | MAE | rgb MAE | SSIM | rgb SSIM | bias | band MAE change | ms",
                rows,
            ),
        ]
    return lines


def _multires_runs(rec: dict, est: str) -> tuple[dict, dict, dict | None] | None:
    """The ``resolution`` study of ``rec`` around the ``est`` centre: the multi-resolution
    and the full-size runs (every filter off) and the filtered centre; None where not run."""
    multi = one(rec, "resolution", center=est, value="multi")
    full = one(rec, "resolution", center=est, value="full")
    if multi is None or full is None:
        return None
    return multi, full, one(rec, "centre", center=est)


def multires_losses(result: dict) -> dict[str, dict[str, float]]:
    """Per sweep estimator and scene, MAE(multi-resolution) / MAE(full size) − 1 on the
    combined obscurance, every filter off."""
    losses: dict[str, dict[str, float]] = {}
    for est in result["meta"]["sweep_estimators"]:
        for rec in result["scenes"]:
            runs = _multires_runs(rec, est)
            if runs is not None:
                losses.setdefault(est, {})[rec["scene"]] = metric(runs[0]) / metric(runs[1]) - 1.0
    return losses


def multires_verdicts(losses: dict[str, dict[str, float]]) -> dict[str, tuple[int, int]]:
    """Per estimator, (scenes where the multi-resolution loss is within MULTIRES_MAX_LOSS,
    scenes)."""
    return {
        est: (sum(x <= MULTIRES_MAX_LOSS for x in by_scene.values()), len(by_scene))
        for est, by_scene in losses.items()
    }


def _multires_row(rec: dict, multi: dict, full: dict, on: dict | None) -> list[str]:
    loss = metric(multi) / metric(full) - 1.0
    small = [b for b in BANDS if multi["bands"][b]["resolution"] > 1]
    per_band = ", ".join(
        f"{b} {pct(metric(multi, 'mae', b) / metric(full, 'mae', b) - 1.0)}" for b in small
    )
    return [
        rec["scene"],
        fmt(metric(full)),
        ms_text(full),
        fmt(metric(multi)),
        ms_text(multi),
        pct(loss),
        "yes" if loss <= MULTIRES_MAX_LOSS else "**no**",
        per_band or "–",
        fmt(metric(multi, "ssim"), 3) + " / " + fmt(metric(full, "ssim"), 3),
        fmt(metric(on)),
        pct(metric(on) / metric(full) - 1.0),
    ]


MULTIRES_HEADER = (
    "scene | full size MAE | ms | multi-res MAE | ms | loss | ≤ 10 % | band MAE loss of the "
    "smaller bands | SSIM multi / full | filtered defaults MAE | vs full"
)


def multires_section(result: dict) -> list[str]:
    """The band resolutions: the multi-resolution defaults against every band at full size."""
    lines = [
        "## Issue 4, target 2: band resolutions",
        "",
        f"Target: the multi-resolution defaults lose no more than {MULTIRES_MAX_LOSS:.0%} of MAE "
        "against every band at full size, both with every filter off (same samples, same angles). "
        "Loss = MAE(multi) / MAE(full) − 1 on the combined obscurance; the last columns add the "
        "filtered defaults against the same full-size, unfiltered frame.",
        "",
    ]
    verdicts = multires_verdicts(multires_losses(result))
    for est in result["meta"]["sweep_estimators"]:
        found = [(rec, _multires_runs(rec, est)) for rec in result["scenes"]]
        rows = [_multires_row(rec, *runs) for rec, runs in found if runs is not None]
        if not rows:
            continue
        held, n = verdicts[est]
        lines += _estimator_table(
            result, est, f"the target holds on {held} of {n} scenes.", MULTIRES_HEADER, rows
        )
    return lines


def _estimator_table(result: dict, est: str, verdict: str, header: str, rows) -> list[str]:
    """A sweep estimator's table under a line naming it (the paper centre's, if so) and saying
    its verdict."""
    own = " (the paper centre's)" if est == result["meta"]["defaults"]["estimator"] else ""
    return ["", f"Estimator `{est}`{own}: {verdict}", "", *md_table(header, rows)]


def _filter_row(rec: dict, est: str, eq: dict) -> tuple[list[str], bool, bool]:
    """One scene's row of the filter section from its :func:`equal_time` comparison, and
    whether the aim holds against the best unfiltered frame within the time and against the
    equal-time one."""
    on, same, bud = eq["filtered"], eq["same_samples"], eq["budget"]
    gain_eq = 1.0 - metric(on) / eq["mae"]
    gain = 1.0 - metric(on) / bud["mae"]
    passed = gain >= FILTER_MIN_GAIN and metric(on, "ssim") > bud["ssim"]
    passed_eq = gain_eq >= FILTER_MIN_GAIN and metric(on, "ssim") > eq["ssim"]
    row = [
        rec["scene"],
        fmt(metric(on)),
        fmt(metric(on, "ssim"), 3),
        f"{band_cost(on):.1f}",
        mae_ssim(same and same["metrics"]["obscurance"]),
        multiplier_text(eq),
        mae_ssim(eq),
        pct(-gain_eq),
        f"{bud['multiplier']:.2f}: {mae_ssim(bud)}",
        pct(-gain),
        "yes" if passed else "**no**",
        fmt(_noise_part(rec, est, on)) + " / " + fmt(_noise_part(rec, est, same)),
    ]
    return row, passed, passed_eq


def _converged_shares(result: dict, est: str) -> tuple[list[float], list[float]]:
    """Per scene, the unfiltered frame's distance to converged as a share of its MAE, and the
    part of that distance the filter takes off."""
    share, cut = [], []
    for rec in result["scenes"]:
        eq = equal_time(rec, est)
        if eq is None or eq["same_samples"] is None:
            continue
        d_on = _noise_part(rec, est, eq["filtered"])
        d_off = _noise_part(rec, est, eq["same_samples"])
        if d_on is not None and d_off:
            share.append(d_off / metric(eq["same_samples"]))
            cut.append(1.0 - d_on / d_off)
    return share, cut


FILTER_HEADER = (
    "scene | filtered MAE | SSIM | band ms (fastest frame)"
    " | unfiltered, same samples: MAE / SSIM | equal-time m"
    " | unfiltered, equal time: MAE / SSIM | MAE change"
    " | best unfiltered within the time: m: MAE / SSIM | MAE change | aim met"
    " | distance to converged, filtered / unfiltered"
)


def filter_section(result: dict) -> list[str]:
    """The per-band filter against the unfiltered single frame at equal frame time."""
    lines = [
        "## Issue 6: the per-band filter at equal frame time",
        "",
        f"Aim: at equal frame time, the filtered frame has at least {FILTER_MIN_GAIN:.0%} lower "
        "MAE than the unfiltered single frame, and a higher SSIM, on every scene. *Filtered*: the "
        "centre as it is. *Unfiltered*: every filter off, the samples of the filtered bands "
        "multiplied by m. *Equal time*: the unfiltered error interpolated at the m where its "
        "band passes cost what the filtered band + filter passes do (a line fitted through the "
        "measured costs in m; every other pass of the frame is the same in both). *Best within "
        "the time*: the lowest unfiltered MAE at that m or below (where more samples raise the "
        "error, the unfiltered frame does better with fewer); the aim is judged against it. "
        "*Distance to converged*: MAE against the same method unfiltered at the converged "
        "sample count, the part of the error that more samples (or a filter) can remove: for an "
        "unbiased estimator the noise, for `paper` also the change of its value with the sample "
        "count. The rest of the error is the method's bias against the reference, which no "
        "filter removes.",
        "",
    ]
    for est in result["meta"]["sweep_estimators"]:
        found = [(rec, equal_time(rec, est)) for rec in result["scenes"]]
        scored = [_filter_row(rec, est, eq) for rec, eq in found if eq is not None]
        if not scored:
            continue
        rows = [row for row, _, _ in scored]
        ok = [passed for _, passed, _ in scored]
        ok_eq = [passed_eq for _, _, passed_eq in scored]
        share, cut = _converged_shares(result, est)
        verdict = (
            f"the aim holds on {sum(ok)} of {len(ok)} scenes against the best unfiltered frame "
            f"within the time ({sum(ok_eq)} of {len(ok_eq)} against the equal-time one)."
        )
        if share:
            verdict += (
                f" The distance to the converged result is a median {statistics.median(share):.0%} "
                "of the unfiltered frame's MAE, and the filter takes a median "
                f"{statistics.median(cut):.0%} off that distance."
            )
        lines += _estimator_table(result, est, verdict, FILTER_HEADER, rows)
    return lines


def _noise_part(
    rec: dict, center: str, run: dict | None, map_name: str = "obscurance"
) -> float | None:
    """MAE of a run's combined obscurance against the converged unfiltered run (stored)."""
    if run is None:
        return None
    return run.get("noise_mae", {}).get(center, {}).get(map_name)


def _grid_relative_lines(meta: dict, recs: list[dict]) -> list[str]:
    """The grid's MAE relative to the defaults' estimator and combination, by samples."""
    d = meta["defaults"]
    n_def = grid_samples(meta)
    ref_vals = {
        rec["scene"]: metric(
            one(rec, "grid", estimator=d["estimator"], combine=d["combine"], samples=n_def)
        )
        for rec in recs
    }
    header = ["estimator", "combine"] + [f"{n}" for n in meta["samples"]]
    rows = []
    for est in meta["estimators"]:
        for comb in meta["combines"]:
            row = [est, comb]
            for n in meta["samples"]:
                rel = [
                    metric(one(rec, "grid", estimator=est, combine=comb, samples=n))
                    / ref_vals[rec["scene"]]
                    for rec in recs
                    if ref_vals[rec["scene"]]
                ]
                row.append(fmt(geomean(rel), 3))
            rows.append(row)
    lines = [
        f"MAE relative to `{d['estimator']}/{d['combine']}/{n_def}` (geometric mean over "
        f"{len(recs)} scenes), by samples per band:",
        "",
        *md_table(header, rows, "ll" + "r" * len(meta["samples"])),
        "",
    ]
    return lines


def _grid_wins_lines(meta: dict, recs: list[dict]) -> list[str]:
    """Per combination and samples, the scenes on which each estimator has the lower MAE."""
    rows = []
    for comb in meta["combines"]:
        for n in meta["samples"]:
            wins = {e: 0 for e in meta["estimators"]}
            for rec in recs:
                vals = {
                    e: metric(one(rec, "grid", estimator=e, combine=comb, samples=n))
                    for e in meta["estimators"]
                }
                wins[min(vals, key=vals.get)] += 1
            rows.append([comb, str(n), *(str(wins[e]) for e in meta["estimators"])])
    lines = [
        "Scenes on which each estimator has the lower combined MAE:",
        "",
        *md_table(
            ["combine", "samples", *meta["estimators"]], rows, "ll" + "r" * len(meta["estimators"])
        ),
        "",
    ]
    return lines


def _grid_band_lines(meta: dict, recs: list[dict]) -> list[str]:
    """Per estimator and band: MAE and pass cost against samples (the defaults' combination
    mode; bands do not depend on the mode)."""
    d = meta["defaults"]
    lines: list[str] = []
    comb0 = d["combine"] if d["combine"] in meta["combines"] else meta["combines"][0]
    most = max(meta["samples"])
    for est in meta["estimators"]:
        rows = []
        grid = lambda rec, n, est=est: one(rec, "grid", estimator=est, combine=comb0, samples=n)  # noqa: E731
        for b in BANDS:
            for n in meta["samples"]:
                runs = [grid(rec, n) for rec in recs]
                rel = [metric(grid(r, n), "mae", b) / metric(grid(r, most), "mae", b) for r in recs]
                mean = {k: statistics.mean(metric(v, k, b) for v in runs) for k in ("mae", "ssim")}
                mean["bias"] = statistics.mean(metric(v, "bias", b) for v in runs)
                ms = [filtered_band_cost(v, b) for v in runs if "pass_ms" in v]
                row = [b, str(n), fmt(mean["mae"]), fmt(geomean(rel), 3), fmt(mean["ssim"], 3)]
                rows.append([*row, fmt(mean["bias"]), fmt(statistics.median(ms), 2) if ms else "–"])
        lines += [
            f"Per band, estimator `{est}` (band map against the traced band; filters and "
            "resolutions at their defaults): mean MAE over the scenes, MAE relative to the "
            f"grid's largest count ({most}, geometric mean), mean SSIM, mean "
            "bias, and the band's pass + filter ms (fastest frame, median over the scenes):",
            "",
            *md_table(
                ["band", "samples", "MAE", "rel. MAE", "SSIM", "bias", "ms"], rows, "llrrrrr"
            ),
            "",
        ]
    return lines


def main_grid_section(result: dict) -> list[str]:
    """The grid: estimator x combination x samples per band."""
    recs = result["scenes"]
    meta = result["meta"]
    lines = [
        "## Estimator × combination × samples",
        "",
        "Every band at the same sample count, every other knob at its default. Each combination "
        "mode is compared with the traced bands combined the same way, so the columns of one "
        "mode measure how well SSO reproduces that mode, not which mode is right. Cells: MAE of "
        "the combined obscurance, geometric mean over the scenes relative to the current "
        "defaults' estimator and combination at the grid's sample count nearest theirs; then, "
        "per mode and count, the number of scenes on which each estimator has the lower MAE.",
        "",
    ]
    return [
        *lines,
        *_grid_relative_lines(meta, recs),
        *_grid_wins_lines(meta, recs),
        *_grid_band_lines(meta, recs),
    ]


def _pattern_table(meta: dict, recs: list[dict], est: str) -> list[str]:
    """The sample patterns around the ``est`` centre, per scene, and against it
    (:func:`quality_choice.versus`: better / worse beyond the seed spread)."""
    rows = []
    for pat in meta["patterns"]:
        pick = lambda rec, pat=pat: one(rec, "pattern", center=est, value=pat)  # noqa: E731
        cells = [f"{mae_ssim(r['metrics']['obscurance'])} / {ms_text(r)}" for r in map(pick, recs)]
        v = versus(recs, est, pick)
        rows.append([pat, *cells, f"{v['wins']} / {v['losses']}"])
    return [
        "Sample pattern: combined MAE / SSIM / ms per scene; scenes better / worse than the "
        "centre beyond the seed spread:",
        "",
        *md_table(["pattern", *(r["scene"] for r in recs), "better / worse"], rows),
        "",
    ]


def _angle_table(meta: dict, recs: list[dict], est: str, b: str) -> list[str]:
    """Band ``b``'s limit angles around the ``est`` centre: band and combined MAE per scene,
    and both relative to the centre (:func:`quality_choice.versus`'s geometric mean)."""
    angles = sorted({t["value"] for rec in recs for t, _ in find(rec, "angle", center=est, band=b)})
    rows = []
    for a in angles:
        pick = lambda rec, a=a: one(rec, "angle", center=est, band=b, value=a)  # noqa: E731
        cells = [f"{fmt(metric(r, 'mae', b))} / {fmt(metric(r))}" for r in map(pick, recs)]
        rel_b, rel_o = versus(recs, est, pick, map_name=b), versus(recs, est, pick)
        mark = " (default)" if a == meta["defaults"]["bands"][b]["angle"] else ""
        rows.append([f"{a:g}°{mark}", *cells, fmt(rel_b["ratio"], 3), fmt(rel_o["ratio"], 3)])
    return [
        f"Limit angle of the {b} band: {b} band MAE / combined MAE per scene; then both "
        "relative to the centre (geometric mean over the scenes):",
        "",
        *md_table(["angle", *(r["scene"] for r in recs), f"{b} rel.", "combined rel."], rows),
        "",
    ]


def sweep_section(result: dict) -> list[str]:
    meta = result["meta"]
    recs = [r for r in result["scenes"] if r.get("sweeps")]
    if not recs:
        return []
    lines = [
        "## One factor at a time",
        "",
        f"Around each centre (the paper centre with estimator "
        f"{' / '.join(f'`{e}`' for e in meta['sweep_estimators'])}), on "
        f"{len(recs)} scenes ({', '.join(r['scene'] for r in recs)}). *Δ* is the change of the "
        "combined MAE against the centre; it counts as a win (or loss) on a scene only where it "
        "exceeds that scene's seed spread.",
        "",
    ]
    for est in meta["sweep_estimators"]:
        lines += [f"### Centre: estimator `{est}`", "", *_pattern_table(meta, recs, est)]
        lines += [line for b in BANDS for line in _angle_table(meta, recs, est, b)]
    return lines


def scene_sections(result: dict) -> list[str]:
    lines = []
    meta = result["meta"]
    for rec in result["scenes"]:
        r = rec["reference"]
        lines += [
            "",
            f"## Scene: {rec['scene']}",
            "",
            f"{rec['triangles']:,} triangles, {rec['coverage']:.0%} of the pixels covered; "
            f"sweeps: {'yes' if rec.get('sweeps') else 'no (grid only)'}. "
            f"Reference: {r['rays']:,} rays in {r['seconds']:.1f} s "
            f"({r['rays_per_second'] / 1e6:.2f} M rays/s, BVH {r['build_seconds']:.2f} s). "
            f"Run time of the scene: {rec['seconds']:.0f} s.",
        ]
        if "heightfield" in rec:
            m = rec["heightfield"]["metrics"]["obscurance"]
            lines.append(
                f"Height-field reference ({rec['heightfield']['triangles']:,} G-buffer triangles) "
                f"vs scene reference, combined obscurance: MAE {fmt(m['mae'])}, RMSE "
                f"{fmt(m['rmse'])}, SSIM {fmt(m['ssim'], 3)}, bias {m['bias']:+.4f}."
            )
        if "noise_rmse" in r:
            n = r["noise_rmse"]
            lines.append(
                "Reference noise (RMSE): "
                + ", ".join(f"{k} {fmt(n[k])}" for k in METRIC_MAPS if k in n)
                + "."
            )
        rows = []
        for tag, run in sorted(
            find(rec, "grid"), key=lambda x: (x[0]["estimator"], x[0]["combine"], x[0]["samples"])
        ):
            m = run["metrics"]
            o = m["obscurance"]
            row = [tag["estimator"], tag["combine"], str(tag["samples"]), ms_text(run)]
            row += [fmt(o["mae"]), fmt(o["rmse"]), fmt(o["ssim"], 3), f"{o['bias']:+.4f}"]
            row += [*(f"{fmt(m[b]['mae'])} / {m[b]['bias']:+.3f}" for b in BANDS)]
            row += [mae_ssim(m["obscurance_rgb"])]
            rows.append(row)
        lines += [
            "",
            *md_table(
                (
                    "estimator | combine | samples | ms | MAE | RMSE | SSIM | bias | low MAE / bias"
                    " | mid MAE / bias | high MAE / bias | rgb MAE / SSIM"
                ),
                rows,
                "lll" + "r" * 9,
            ),
        ]
        if rec.get("plot"):
            lines += ["", f"![{rec['scene']} error]({rec['plot']})"]
        if rec.get("gallery"):
            lines += ["", f"The paper centre against the reference ({meta['spp']} spp):", ""]
            lines += [f"![{rec['scene']} gallery]({p})" for p in rec["gallery"]]
    return lines


def temporal_section(result: dict) -> list[str]:
    if "temporal" not in result:
        return []
    return [*quality_temporal_report.section(result["temporal"]), ""]


def write_report(result: dict, out: Path) -> Path:
    meta = result["meta"]
    img_dir = out / "img"
    for rec in result["scenes"]:
        rec["plot"] = str(plot_scene(rec, img_dir).relative_to(out))
    sweep_plots = {}
    for est in meta["sweep_estimators"]:
        p = plot_sweeps(result, est, img_dir)
        if p:
            sweep_plots[est] = str(p.relative_to(out))
    sweep_scenes = [r["scene"] for r in result["scenes"] if r.get("sweeps")]
    losses = multires_losses(result)
    multires = multires_verdicts(losses)
    choice_lines, recommended = choice_section(result, multires)
    # The sections other scripts write into the report (benchmarks/estimators.py near the top,
    # benchmarks/learned.py score at the end), kept across reruns.
    kept = {name: read_section(out / "quality.md", name) for name in ("estimators", "learned")}
    lines = [
        "# Quality: SSO against a ray-traced reference",
        "",
        f"Generated by `{meta['command']}` on {meta['date']} ({meta['machine']}; GL: "
        f"{meta['gl_renderer']}; code at {meta.get('git', {}).get('head', '?')[:10]}). Image "
        f"size {meta['size'][0]}x{meta['size'][1]}, reference {meta['spp']} rays per pixel, frame "
        f"times (*ms*) the median of {meta['rounds']} × {meta['frames']} frames interleaved over "
        "each scene's configurations; the cost comparisons (equal frame time, a band's cost) use "
        "each pass's fastest frame, since other load on the shared machine only adds time. Run "
        f"time {meta['seconds'] / 60:.1f} min. Scenes: "
        f"{', '.join(r['scene'] for r in result['scenes'])}; one-factor sweeps on "
        f"{', '.join(sweep_scenes) if sweep_scenes else 'none'}. Raw numbers: "
        f"[bench/quality.json](bench/quality.json).",
        "",
        "**Reference** (`obscurances.trace`): at every covered pixel of the SSO G-buffer, "
        "cosine-weighted rays over the flat normal's hemisphere against the whole scene (Embree), "
        "nearest hit d, per band W = mean of ρ(d/d_max) (1 for no hit within d_max) and colour "
        "bleeding as the SSO pass defines it; the combined map applies the same combination mode "
        "to the traced bands. The reference integrates the whole hemisphere, so a band's limit "
        "angle is an error knob here, and its reaches d_max are the defaults' (they define what "
        "is measured and are not tuned against themselves). **Metrics** "
        "(`obscurances.compare`): over covered pixels; bias = mean(SSO − reference), positive = "
        "SSO too bright; SSIM over the image with the background equal in both, averaged over "
        "covered pixels. Frame times on llvmpipe on a 2-core machine shared with other work: "
        "single frames vary by half their median, so differences in *ms* under about 15 % are "
        "within their noise; the error metrics are deterministic (same numbers on every run).",
        "",
        *([kept["estimators"], ""] if kept["estimators"] else []),
        "## The paper centre",
        "",
        *defaults_text(meta["defaults"]),
        "",
        *summary_section(result),
        *alternatives_section(result),
        "",
        *multires_section(result),
        "",
        *filter_section(result),
        "",
        *temporal_section(result),
        *choice_lines,
        "",
        *main_grid_section(result),
        *sweep_section(result),
    ]
    for est, p in sweep_plots.items():
        lines += [f"![sweeps around the {est} centre]({p})", ""]
    lines += scene_sections(result)
    text = "\n".join(lines).rstrip("\n") + "\n"
    if kept["learned"]:
        text += f"\n{kept['learned']}\n"
    path = out / "quality.md"
    path.write_text(text)
    write_verdicts(meta, losses, multires, recommended, out / SUMMARY_NAME)
    return path


def write_verdicts(meta: dict, losses: dict, multires: dict, recommended, path: Path) -> None:
    """The verdicts other reports quote (docs/performance.md, issue 4's target 2), small and
    readable beside the raw record."""
    target2 = {e: {"holds": h, "scenes": n, "loss": losses[e]} for e, (h, n) in multires.items()}
    keep = ("command", "date", "git", "defaults")
    summary = {**{k: meta.get(k, {}) for k in keep}, "max_loss": MULTIRES_MAX_LOSS}
    write_json(path, {**summary, "issue4_target2": target2, "recommended": recommended})
