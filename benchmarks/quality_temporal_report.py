"""The temporal part of the quality report (benchmarks/quality_temporal.py's record): one
function per part (accumulation, flicker, animation, cost) and one per verdict.
"""

from __future__ import annotations

import statistics

import common
from quality_record import at_cost, metric, multiplier_text
from toolkit import fmt, mae_ssim, md_table, pct

from obscurances.settings import BANDS, Pattern

GHOST_WINDOWS = (1, 4)  # uncovered within the last w frames; temporal_frames is added
# A mean signed difference between the accumulated frame and the mean of the single frames it
# accumulates beyond this is a drift, not noise: averaged over thousands of pixels, the mean of
# 60 frames leaves a residual noise two orders of magnitude below the single frame's flicker
# (0.02-0.04 per pixel on the built-in scenes).
DRIFT_TOL = 0.005
# Excess darkness (temporal off − on) of the uncovered pixels beyond the control's that counts as
# a ghost: the same order as DRIFT_TOL, far below one frame's per-pixel noise (about 0.1).
GHOST_TOL = 0.005


# ----------------------------------------------------------------------------------------------
# Reading the record
# ----------------------------------------------------------------------------------------------
def _runs(rec: dict, kind: str) -> list[dict]:
    return [r for r in rec["runs"] if r["kind"] == kind]


def _temporal_at(rec: dict, n: int) -> dict | None:
    return next((r for r in _runs(rec, "temporal") if r["frames"] == n), None)


def _unfiltered_at(rec: dict, m: float) -> dict | None:
    return next((r for r in _runs(rec, "unfiltered") if r["multiplier"] == m), None)


def _default(rec: dict) -> dict:
    """The default frame of a still-camera scene (filters on, temporal off)."""
    return _runs(rec, "default")[0]


def _mae_ssim(run: dict | None) -> str:
    """A run's combined obscurance as a "MAE / SSIM" cell."""
    return mae_ssim(None if run is None else run["metrics"]["obscurance"])


def _cost(run: dict) -> float:
    """A frame's ms for cost comparisons: its fastest timed frame (other load on the shared
    machine only ever adds time), as quality.py's equal-time comparison."""
    return run["frame_ms_min"]


def _temporal_ms(run: dict, key: str = "pass_ms") -> float:
    return sum(v for k, v in run[key].items() if k.endswith("_temporal"))


def equal_time(rec: dict) -> dict | None:
    """The unfiltered single frame at the accumulating frame's cost: the report's equal-time
    rule (:func:`quality_record.at_cost`) on whole frames, x the sample multiplier m."""
    on = _temporal_at(rec, rec["temporal_frames"])
    unf = sorted(_runs(rec, "unfiltered"), key=lambda r: r["multiplier"])
    if on is None or "frame_ms_min" not in on or len(unf) < 2:
        return None
    curve = [(r["multiplier"], r) for r in unf]
    eq = at_cost(curve, _cost, _cost(on), lambda r: {"mae": metric(r), "ssim": metric(r, "ssim")})
    gain = 1.0 - metric(on) / eq["budget"]["mae"]
    return {
        "temporal": on,
        "multiplier": eq["x"],
        "beyond": eq["beyond"],
        "interp": eq["interp"],
        "budget": eq["budget"],
        "gain": gain,
        "met": gain >= common.FILTER_MIN_GAIN and metric(on, "ssim") > eq["budget"]["ssim"],
    }


def _rel(a: float | None, b: float | None) -> float | None:
    """a / b − 1, None where b is not positive."""
    return None if a is None or b is None or b <= 0 else a / b - 1.0


def _median(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def _yes(ok: bool) -> str:
    return "yes" if ok else "**no**"


def _count(oks: list[bool]) -> str:
    return f"{sum(oks)} of {len(oks)}"


# ----------------------------------------------------------------------------------------------
# Report
# ----------------------------------------------------------------------------------------------
def section(result: dict) -> list[str]:
    """The report section (markdown lines) from :func:`run`'s dict."""
    meta = result["meta"]
    cap = meta["temporal_frames"]
    recs = result["scenes"]
    lines = [
        "## Issue 6: temporal accumulation, flicker, animation and feature costs",
        "",
        f"Measured by `benchmarks/quality_temporal.py` at {meta['size'][0]}x{meta['size'][1]} "
        f"({meta['gl_renderer']}) in {meta['seconds'] / 60:.1f} min, against the same "
        f"ray-traced reference ({meta['spp']} rays per pixel, seed 1) and with the same "
        "metrics as above. *Temporal*: `SSOSettings(temporal=True)`, every other setting at its "
        f"default (history cap `temporal_frames` = {cap}); *default*: filters on, temporal "
        "off; *unfiltered*: every band filter off. *Distance to converged*: MAE against the same "
        f"method unfiltered at {meta['converged_samples']} samples per band, the part of the "
        "error that more samples can remove (see the filter section above); the rest is the "
        "estimator's bias against the reference, which neither a filter nor accumulation "
        "removes.",
    ]
    lines += _accumulation_part(result, recs, cap)
    lines += _flicker_part(result, recs, cap)
    lines += _animation_part(result, cap)
    lines += _cost_part(result, recs)
    lines += _verdict_part(result, recs, cap)
    return lines


def _accumulation_tables(meta: dict, recs: list[dict], cap: int, ns: list[int]) -> list[str]:
    """The still camera's MAE / SSIM by frames accumulated, with colour bleeding and the
    distance to converged."""
    lines = [
        "",
        "### Accumulation on a still camera, at equal frame time",
        "",
        f"Aim: at equal frame time, the frame with filtering and temporal accumulation has at "
        f"least {meta['aim_gain']:.0%} lower MAE and a higher SSIM than the unfiltered single "
        "frame, on every scene. An accumulated frame of a still view costs one frame plus the "
        "temporal passes, so the unfiltered frame gets that time as samples: every band's "
        f"samples times m (m = {', '.join(f'{m:g}' for m in meta['multipliers'])}, timed "
        f"interleaved with the temporal frame, {meta['rounds']} rounds of {meta['frames']} "
        "frames, each frame's fastest time), m at equal time from a line fitted through those "
        "costs, and the aim judged against the best unfiltered frame within that time after "
        f"{cap} accumulated frames (the history cap). Combined obscurance, MAE / SSIM:",
        "",
    ]
    rows = []
    for rec in recs:
        runs = [_unfiltered_at(rec, 1.0), _default(rec)]
        cells = [_mae_ssim(r) for r in runs]
        cells += [_mae_ssim(r) if (r := _temporal_at(rec, n)) else "–" for n in ns]
        rows.append([rec["scene"], *cells])
    lines += md_table(
        ["scene", "unfiltered", "default", *(f"temporal, {_frames(n)}" for n in ns)], rows
    )
    lines += [
        "",
        "With colour bleeding (`obscurance_rgb`), MAE; and the distance to converged of the "
        "combined obscurance:",
        "",
    ]
    rows = []
    for rec in recs:
        unf, dft = _unfiltered_at(rec, 1.0), _default(rec)
        row = [rec["scene"]]
        row += [fmt(metric(r, "mae", "obscurance_rgb")) for r in (unf, dft, _temporal_at(rec, cap))]
        row += [fmt(unf["distance_to_converged"]), fmt(dft["distance_to_converged"])]
        ts = [_temporal_at(rec, n) for n in ns]
        rows.append([*row, *(fmt(t["distance_to_converged"]) if t else "–" for t in ts)])
    head = f"scene | rgb MAE unfiltered | rgb default | rgb temporal {cap} | distance unfiltered"
    return lines + md_table(head + " | default" + "".join(f" | temporal {n}" for n in ns), rows)


def _accumulation_equal_time(recs: list[dict], cap: int) -> list[str]:
    """The accumulated frame against the unfiltered one at equal frame time."""
    rows, oks = [], []
    for rec in recs:
        eq = equal_time(rec)
        if eq is None:
            continue
        on, bud = eq["temporal"], eq["budget"]
        oks.append(eq["met"])
        row = [rec["scene"], f"{_default(rec)['frame_ms_min']:.1f}", f"{_cost(on):.1f}"]
        row += [f"{_temporal_ms(on):.1f}", f"{_cost(_unfiltered_at(rec, 1.0)):.1f}"]
        row += [multiplier_text(eq), mae_ssim(eq["interp"])]
        row += [f"{bud['multiplier']:.2f}: {mae_ssim(bud)}", _mae_ssim(on), pct(-eq["gain"])]
        row += [_yes(eq["met"])]
        rows.append(row)
    lines = [
        "",
        f"Equal frame time: the aim holds on {_count(oks)} scenes.",
        "",
        *md_table(
            "scene | default frame ms | temporal frame ms | temporal passes ms (median) | "
            "unfiltered frame ms | equal-time m | unfiltered at equal time: MAE / SSIM | best "
            f"unfiltered within the time: m: MAE / SSIM | temporal, {cap} frames: MAE / SSIM | "
            "MAE change | aim met",
            rows,
        ),
    ]
    return lines


def _accumulation_limit(recs: list[dict], ns: list[int]) -> list[str]:
    """The first frame against the still image, and where accumulation should converge."""
    same = [rec["first_frame_is_still_image"] for rec in recs]
    lines = [
        "",
        f"The first accumulated frame is the still image bit for bit on {_count(same)} scenes "
        "(the history starts with the default frame).",
    ]
    limits = [rec for rec in recs if rec.get("flicker")]
    if limits:
        rows = []
        for rec in limits:
            lim = rec["flicker"]["single_filtered_mean"]
            vs = [(_temporal_at(rec, n) or {}).get("vs_single_mean") for n in ns]
            cells = [f"{fmt(v['mae'])} / {v['bias']:+.4f}" if v else "–" for v in vs]
            rows.append([rec["scene"], _mae_ssim(lim), fmt(lim["distance_to_converged"]), *cells])
        lines += [
            "",
            "What accumulation should converge to, on the flicker scenes: the mean of the "
            f"{limits[0]['flicker']['frames']} filtered single frames with the same advancing "
            "pattern (the filter's weights come from the G-buffer, not from the values, so "
            "averaging and filtering commute up to its range clamp). Its error against the "
            "reference (MAE / SSIM) and distance to converged, and the accumulated frame against "
            "it after N frames (MAE / mean signed difference, positive: the accumulation is "
            "brighter):",
            "",
            *md_table(
                "scene | mean of single frames: MAE / SSIM | its distance to converged"
                + "".join(f" | temporal {n} vs that mean" for n in ns),
                rows,
            ),
        ]
    return lines


def _accumulation_part(result, recs, cap) -> list[str]:
    meta = result["meta"]
    ns = sorted({n for rec in recs for n in rec["ns"]})
    return [
        *_accumulation_tables(meta, recs, cap, ns),
        *_accumulation_equal_time(recs, cap),
        *_accumulation_limit(recs, ns),
    ]


def _flicker_ratios(recs: list[dict]) -> list[tuple[dict, float]]:
    """The flicker scenes, each with how many times less its accumulation flickers than its
    unfiltered single frames."""
    out = []
    for r in recs:
        if f := r.get("flicker"):
            out.append((r, f["single_unfiltered"]["mean"] / f["accumulated"]["mean"]))
    return out


def _flicker_part(result, recs, cap) -> list[str]:
    meta = result["meta"]
    ratios = _flicker_ratios(recs)
    if not ratios:
        return []
    rows, oks = [], []
    for rec, ratio in ratios:
        fl = rec["flicker"]
        su, sf, acc = fl["single_unfiltered"], fl["single_filtered"], fl["accumulated"]
        oks.append(ratio >= meta["aim_flicker"])
        steady = su["steady"] / acc["steady"] if su["steady"] and acc["steady"] else None
        row = [rec["scene"], fmt(su["mean"]), fmt(sf["mean"]), fmt(acc["mean"]), f"{ratio:.1f}"]
        row += [_yes(ratio >= meta["aim_flicker"]), f"{sf['mean'] / acc['mean']:.1f}"]
        row += ["–" if steady is None else f"{steady:.1f}"]
        rows.append(row)
    return [
        "",
        "### Flicker on a still camera",
        "",
        "Mean |O_t − O_t−1| of the combined obscurance over covered pixels, "
        f"{meta['flicker_frames']} frames of a still view whose sample pattern advances every "
        "frame. *Single*: no history "
        "(`temporal_frames` = 1, so the pattern turns but nothing is kept; with temporal off the "
        "pattern would not move at all), unfiltered or with the default filters; *accumulated*: "
        f"temporal on. Aim: at least {meta['aim_flicker']:g} times lower than the unfiltered "
        f"single frames; it holds on {_count(oks)} scenes. *After the cap*: the same over the "
        f"frames after the {cap}th, when the history is full.",
        "",
        *md_table(
            (
                "scene | single, unfiltered | single, filtered | accumulated | ratio to unfiltered"
                " | aim met | ratio to filtered | ratio to unfiltered after the cap"
            ),
            rows,
        ),
    ]


def _animation_part(result, cap) -> list[str]:
    anims = result["animations"]
    if not anims:
        return []
    meta = result["meta"]
    lines = [
        "",
        "### Animated scenes",
        "",
        f"Each animation as `obscurances animate NAME` renders it, at {meta['fps']:g} fps from "
        "t = 0 with temporal on (so the history holds every preceding frame); at the frames "
        "listed, the reference traced against that frame's scene and camera, and the same frame "
        "with temporal off (default) and unfiltered. Combined obscurance, MAE / SSIM:",
        "",
    ]
    rows = []
    for a in anims:
        desc = a["camera_path"] + (
            ", moving " + ", ".join(a["moving_parts"]) if a["moving_parts"] else ""
        )
        for fr in a["measured"]:
            m = fr["metrics"]
            on, off = m["temporal"]["obscurance"], m["default"]["obscurance"]
            row = [a["animation"], desc, f"{fr['t']:.2f} ({fr['history_frames']})"]
            row += [mae_ssim(m["unfiltered"]["obscurance"]), mae_ssim(off), mae_ssim(on)]
            row += [pct(_rel(on["mae"], off["mae"])), f"{on['ssim'] - off['ssim']:+.3f}"]
            rows.append(row)
    lines += md_table(
        (
            "animation | camera, moving | t s (frames so far) | unfiltered"
            " | temporal off (default) | temporal on | MAE change, on vs off | SSIM change"
        ),
        rows,
        "lll" + "r" * 5,
    )
    return lines + _ghost_lines([a for a in anims if a.get("ghost")], cap)


def _ghost_lines(ghosts: list[dict], cap: int) -> list[str]:
    """The ghosting table of the animations with a still camera (none: no lines)."""
    if not ghosts:
        return []
    lines = [
        "",
        "Ghosting at disocclusions (still camera): the pixels that show a static part now but "
        "showed a moving one in at least one of the last w frames, pooled over the measured "
        "frames; *excess darkness* = temporal off − temporal on (positive: the accumulated "
        "frame is darker, as a ghost of the moving part's occlusion would make it), and "
        "each against the reference (reference − frame; positive: darker than the truth). "
        "*Control*: static pixels that nothing crossed during the last "
        f"{cap} frames. The off frame is a single frame, so its per-pixel noise enters the "
        "maximum and the 95th percentile; the mean is what a ghost would shift.",
        "",
    ]
    rows = []
    for a in ghosts:
        keys = [f"uncovered_{w}" for w in a["ghost_windows"]] + ["control"]
        for key in keys:
            g = a["ghost"].get(key)
            if not g or not g.get("pixels"):
                continue
            label = "control" if key == "control" else f"uncovered, last {key.split('_')[1]}"
            row = [a["animation"], label, f"{g['pixels']:,}", fmt(g["off_minus_on_mean"])]
            row += [fmt(g["off_minus_on_p95"]), fmt(g["off_minus_on_max"])]
            row += [fmt(g["ref_minus_off_mean"]), fmt(g["ref_minus_on_mean"])]
            rows.append(row)
    lines += md_table(
        (
            "animation | pixel set | pixels | excess darkness: mean | 95th pct | max"
            " | reference − off: mean | reference − on: mean"
        ),
        rows,
        "ll" + "r" * 6,
    )
    return lines


def _cost_part(result, recs) -> list[str]:
    costs = [r for r in recs if r["scene"] in result["meta"]["cost_scenes"]]
    if not costs:
        return []
    meta = result["meta"]
    rows = []
    for rec in costs:
        dft = _default(rec)
        unf = _unfiltered_at(rec, 1.0)
        tmp = _temporal_at(rec, rec["temporal_frames"])
        pats = {dft["pattern"]: dft, **{r["pattern"]: r for r in _runs(rec, "pattern")}}
        pm = dft["pass_ms"]
        extra = sum(tmp["pass_ms"].get(k, 0.0) - pm.get(k, 0.0) for k in ("gbuffer", "downsample"))
        row = [rec["scene"], f"{rec['triangles']:,}"]
        row += [f"{r['frame_ms']:.1f}" for r in (unf, dft, tmp)]
        row += [f"{sum(v for k, v in pm.items() if k.endswith('_filter')):.1f}"]
        row += [" / ".join(f"{tmp['pass_ms'].get(f'{b}_temporal', 0.0):.1f}" for b in BANDS)]
        row += [f"{extra:+.1f}"]
        for r in (pats.get(pt.name.lower()) for pt in Pattern):
            bands = sum(r["pass_ms"].get(b, 0.0) for b in BANDS) if r else 0.0
            row.append(f"{bands:.1f} / {r['frame_ms']:.1f}" if r else "–")
        rows.append(row)
    return [
        "",
        "### Cost of each feature",
        "",
        f"Milliseconds per frame at {meta['size'][0]}x{meta['size'][1]}, medians over "
        f"{meta['rounds']} × {meta['frames']} frames interleaved per scene "
        "(`Renderer.render(timing=True)`: wall clock per pass closed by `ctx.finish()`). On "
        "llvmpipe single frames vary by half their median; differences under about 15 % are "
        "noise. *Filter passes*: the default frame's; *temporal passes* per band; *motion "
        "extra*: what the temporal frame's G-buffer and downsampling cost more than the default "
        "frame's (a still view draws no motion target: its motion is the camera's, made in the "
        "temporal pass; an animation's frames draw one); patterns: the three band passes / the "
        "frame.",
        "",
        *md_table(
            "scene | triangles | unfiltered frame | default frame | temporal frame | filter passes "
            "| temporal passes low / mid / high | motion extra"
            + "".join(f" | {p.name.lower()}: bands / frame" for p in Pattern),
            rows,
        ),
    ]


def _frames(n: int) -> str:
    return f"{n} frame" + ("" if n == 1 else "s")


def _scenes(n: int) -> str:
    return f"{n} scene" + ("" if n == 1 else "s")


def _span(xs: list[float], fmt: str = "{:.1f}") -> str:
    lo, hi = fmt.format(min(xs)), fmt.format(max(xs))
    return lo if lo == hi else f"{lo} to {hi}"


def _drift(recs, cap) -> dict | None:
    """The accumulation after twice the cap against the mean of its own single frames (the
    flicker scenes), and that mean's error against the reference."""
    pairs = []
    for rec in recs:
        r = _temporal_at(rec, 2 * cap)
        if rec.get("flicker") and r and "vs_single_mean" in r:
            pairs.append((rec, r, rec["flicker"]["single_filtered_mean"]))
    if not pairs:
        return None
    bias = _median(r["vs_single_mean"]["bias"] for _, r, _ in pairs)
    return {
        "scenes": len(pairs),
        "mae": _median(r["vs_single_mean"]["mae"] for _, r, _ in pairs),
        "bias": bias,
        "drifts": abs(bias) > DRIFT_TOL,
        "vs_own_limit": _median(_rel(metric(r), metric(lim)) for _, r, lim in pairs),
        "limit_vs_default": _median(
            _rel(metric(lim), metric(_default(rec))) for rec, _, lim in pairs
        ),
    }


def _accumulation_verdict(meta: dict, recs: list[dict], eqs: list, cap: int, drift) -> list[str]:
    """Accumulation at equal frame time, against the unfiltered and the default frame."""
    met = [eq["met"] for _, eq in eqs]
    unf_d = [_unfiltered_at(rec, 1.0)["distance_to_converged"] for rec, _ in eqs]
    unf_mae = [metric(_unfiltered_at(rec, 1.0)) for rec, _ in eqs]
    t_d = [eq["temporal"]["distance_to_converged"] for _, eq in eqs]
    vs_default = [_rel(metric(eq["temporal"]), metric(_default(rec))) for rec, eq in eqs]
    share = _median(d / e for d, e in zip(unf_d, unf_mae, strict=True) if e > 0)
    change = _median(_rel(a, b) for a, b in zip(t_d, unf_d, strict=True))
    cost = _median(_rel(_cost(eq["temporal"]), _cost(_default(rec))) for rec, eq in eqs)
    ssim_up = sum(metric(eq["temporal"], "ssim") > eq["budget"]["ssim"] for _, eq in eqs)
    gain = _median(eq["gain"] for _, eq in eqs)
    text = (
        f"**Accumulation at equal frame time.** After {cap} frames the aim holds on "
        f"{_count(met)} scenes: the MAE changes by a median {pct(-gain)} "
        "against the best unfiltered frame within the same time (SSIM higher on "
        f"{ssim_up} of {len(eqs)}), and by a median {pct(_median(vs_default))} against the "
        f"default frame, while a temporal frame costs a median {pct(cost)} more than a "
        f"default one. The distance to converged is a median {share:.0%} of the unfiltered "
        f"frame's MAE, and accumulation changes it by a median {pct(change)}. At best, "
        "accumulation reaches the mean of the per-frame estimate over the turning pattern: "
        f"for `{meta['defaults']['estimator']}`, whose value changes with the sample count, "
        "that is neither the many-sample value nor the reference, so the estimator's own "
        "error stays."
    )
    if drift:
        text += (
            f" On the {_scenes(drift['scenes'])} where that mean was measured, it has a "
            f"median {pct(drift['limit_vs_default'])} MAE against the default frame's (the "
            f"most accumulation could gain there), while after {2 * cap} frames the "
            f"accumulated frame is a median {drift['mae']:.4f} (MAE) from it, with a median "
            f"signed difference of {drift['bias']:+.4f}, and its own MAE a median "
            f"{pct(drift['vs_own_limit'])} from the mean's."
        )
        if drift["drifts"]:
            text += (
                " So the accumulation does not converge to the mean of its own frames: it "
                "drifts " + ("brighter" if drift["bias"] > 0 else "darker") + ", an error "
                "of the temporal pass, not of the estimator."
            )
    return [text, ""]


def _flicker_verdict(meta: dict, recs: list[dict]) -> tuple[list[str], bool | None]:
    """Flicker against the aim; whether it holds everywhere (None: not measured)."""
    ratios = [x for _, x in _flicker_ratios(recs)]
    if not ratios:
        return [], None
    ok = [x >= meta["aim_flicker"] for x in ratios]
    return [
        f"**Flicker.** Accumulation flickers {_span(ratios)} times less than unfiltered "
        f"single frames with the same advancing pattern; the {meta['aim_flicker']:g}× aim "
        f"holds on {_count(ok)} scenes. Steadiness of a sequence of frames of one view (the "
        "viewer, `animate`, `render --frames N`) is what accumulation buys.",
        "",
    ], all(ok)


def _ghost_text(a: dict) -> str:
    """The uncovered pixels' excess darkness of animation ``a`` against its control and the
    reference (empty where not measured)."""
    w = GHOST_WINDOWS[-1]
    g = (a.get("ghost") or {}).get(f"uncovered_{w}")
    c = (a.get("ghost") or {}).get("control")
    if not (g and g.get("pixels") and c and c.get("pixels")):
        return ""
    excess = g["off_minus_on_mean"] - c["off_minus_on_mean"]
    text = (
        f" On `{a['animation']}`, the excess darkness (off − on) of the "
        f"{g['pixels']:,} pixel-frames uncovered in the last {w} frames averages "
        f"{g['off_minus_on_mean']:+.4f}, against {c['off_minus_on_mean']:+.4f} on the "
        f"control (largest single pixel {g['off_minus_on_max']:.3f}, control "
        f"{c['off_minus_on_max']:.3f}, one frame's noise): "
        + (
            f"{excess:+.4f} beyond the control."
            if excess > GHOST_TOL
            else "no darkness beyond the control's."
        )
    )
    # Darker than off is a ghost only where it is darker than the truth: the pixels
    # beside a box that just moved may still be obscured by it (the reference says).
    tail_on, tail_off = g["ref_minus_on_p95"], g["ref_minus_off_p95"]
    closer = abs(g["ref_minus_on_mean"]) < abs(g["ref_minus_off_mean"])
    text += (
        f" Against the reference there, the accumulated frame is "
        f"{'closer' if closer else 'farther'} on the mean (reference − frame "
        f"{g['ref_minus_on_mean']:+.4f} on, {g['ref_minus_off_mean']:+.4f} off), and "
        f"its 95th percentile of darkness beyond the truth is {tail_on:.4f} against "
        f"{tail_off:.4f} off: "
        + (
            f"a faint ghost in the tail ({tail_on - tail_off:+.4f}): some of these "
            "pixels keep a darkness the present scene does not have."
            if tail_on - tail_off > GHOST_TOL
            else "no ghost."
        )
    )
    return text


def _animation_verdict(result: dict) -> tuple[list[str], tuple[int, int] | None]:
    """Temporal on against off in the animations; (frames better, frames) or None."""
    lines: list[str] = []
    anims = result["animations"]
    anim_better = None
    if anims:
        changes, better = [], []
        for a in anims:
            for fr in a["measured"]:
                on = fr["metrics"]["temporal"]["obscurance"]["mae"]
                off = fr["metrics"]["default"]["obscurance"]["mae"]
                if off > 0:  # a frame with nothing to obscure (an outside wall) says nothing
                    changes.append(on / off - 1.0)
                    better.append(on < off)
        anim_better = (sum(better), len(better))
        text = (
            f"**Animation.** Over {len(changes)} measured frames of {len(anims)} animations (with "
            f"something to obscure), temporal on has the lower MAE against each frame's own "
            f"reference on {sum(better)}"
            + (
                f" (median change {pct(_median(changes))}, from {pct(min(changes))} to "
                f"{pct(max(changes))})."
                if changes
                else "."
            )
        )
        for a in anims:
            text += _ghost_text(a)
        lines += [text, ""]
    return lines, anim_better


def _cost_verdict(meta: dict, recs: list[dict]) -> list[str]:
    """The temporal passes' cost on the cost scenes."""
    lines: list[str] = []
    costs = [r for r in recs if r["scene"] in meta["cost_scenes"]]
    if costs:
        parts = []
        for rec in costs:
            tmp = _temporal_at(rec, rec["temporal_frames"])
            dft = _default(rec)
            parts.append(
                f"{rec['scene']} {_temporal_ms(tmp):.1f} ms of temporal passes, frame "
                f"{dft['frame_ms']:.1f} → {tmp['frame_ms']:.1f} ms"
            )
        lines += [
            f"**Cost.** At {meta['size'][0]}x{meta['size'][1]} (medians): "
            + "; ".join(parts)
            + ".",
            "",
        ]
    return lines


def _default_verdict(recs, met, drift, flicker_ok, anim_better) -> list[str]:
    """Whether temporal should be on by default, for a single frame and for sequences."""
    identical = all(rec["first_frame_is_still_image"] for rec in recs)
    text = "**On by default?** " + (
        "A single `render` frame is the first of an accumulation, identical to the "
        "temporal-off image on every scene, so it would only pay the temporal passes: "
        "`SSOSettings.temporal` stays off for `render`. "
        if identical
        else "The first accumulated frame is not the still image on every scene, as the "
        "renderer promises it is: a bug to fix before any default changes. "
    )
    worse = drift is not None and drift["drifts"]
    anim_worse = anim_better is not None and anim_better[0] * 2 < anim_better[1]
    if flicker_ok and not worse and not anim_worse:
        text += (
            "For sequences of frames (the viewer, `animate`, `render --frames N`) the "
            "flicker aim holds everywhere it was measured and moving scenes lose nothing, "
            "so those accumulate by default (`cli.settings_from_args(sequence=True)`; "
            "`--no-temporal` turns it off)"
            + (
                "."
                if all(met)
                else f", for stability: the accuracy aim at equal frame time holds on "
                f"{_count(met)} scenes only."
            )
        )
    elif flicker_ok:
        text += (
            "For sequences of frames (the viewer, `animate`, `render --frames N`) the "
            "flicker aim holds everywhere it was measured, but "
            + (
                "the accumulation drifts away from the mean of its frames"
                + (" and " if anim_worse else "")
                if worse
                else ""
            )
            + (
                f"moving scenes get worse (lower MAE on {anim_better[0]} of "
                f"{anim_better[1]} animated frames)"
                if anim_worse
                else ""
            )
            + ", so temporal should stay opt-in (`--temporal`) until that is fixed; "
            "steadiness is then worth turning it on for the viewer and `animate`."
        )
    elif flicker_ok is not None:
        text += (
            "The flicker aim does not hold on every scene measured, so temporal should stay "
            "opt-in (`--temporal`) for every use."
        )
    lines = [text]
    return lines


def _verdict_part(result, recs, cap) -> list[str]:
    """One paragraph per aim, every statement read from the numbers."""
    meta = result["meta"]
    eqs = [(rec, equal_time(rec)) for rec in recs]
    eqs = [(rec, eq) for rec, eq in eqs if eq is not None]
    drift = _drift(recs, cap)
    met = [eq["met"] for _, eq in eqs]
    flicker_lines, flicker_ok = _flicker_verdict(meta, recs)
    animation_lines, anim_better = _animation_verdict(result)
    return [
        "",
        "### Verdict",
        "",
        *(_accumulation_verdict(meta, recs, eqs, cap, drift) if eqs else []),
        *flicker_lines,
        *animation_lines,
        *_cost_verdict(meta, recs),
        *(_default_verdict(recs, met, drift, flicker_ok, anim_better) if eqs else []),
    ]
