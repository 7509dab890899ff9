"""The sections of docs/performance.md that the cost model and the peer run fill (moved out of
benchmarks/cost_model.py, whose functions had grown past 80 lines): the peers' tables, the cost
model's tables and the analysis of where the time goes. ``performance_doc.py`` assembles the
document. Standard library only, as toolkit.py.
"""

from __future__ import annotations

from pathlib import Path

from toolkit import md_table

TRIANGLE_SIZE = (800, 600)  # cost_model.py's size of the triangle sweep and the vertex probes


def _f(x: float, nd: int = 1) -> str:
    return f"{x:,.{nd}f}"


def _mib(b: float) -> str:
    return f"{b / 2**20:,.1f}"


def _produced_by(command: str, how: str = "") -> list[str]:
    """A section's command, as a code block."""
    return [f"Produced by{how}:", "", "```", command, "```", ""]


def _peers_intro(peers: dict) -> list[str]:
    L = ["## Peers: PyVista `enable_ssao()`, Panda3D AO (target 3)", ""]
    L += [
        *_produced_by(
            peers["command"], " (one run, tools interleaved A B C … per round and camera)"
        ),
        f"Model `{Path(peers['model']).name}` ({peers['triangles']:,} triangles, the mesh "
        f"obscurances loaded through trimesh handed to every tool), "
        f"{peers['size'][0]}x{peers['size'][1]}, {peers['rounds']} rounds x "
        f"{peers['frames_per_round']} frames per tool and camera after "
        f"{_f(peers['warmup_s'])} s warm-up each; started {peers['started']}, "
        f"load average {peers['machine']['loadavg_start']} at the start and "
        f"{peers['machine']['loadavg_end']} at the end ({peers['machine']['cpus']} CPUs), "
        f"wall time {_f(peers['wall_s'], 0)} s. Raw numbers: [bench/peers.json](bench/peers.json).",
        "",
        "The ratio is each peer frame's time over the median obscurances frame of the same round "
        "and camera; the median, min and max are over all those pairs.",
        "",
    ]
    return L


def _peers_tables(peers: dict) -> list[str]:
    L = []
    for case, per_tool in peers["cases"].items():
        cam = peers["cameras"][case]
        L += [
            f"### Camera `{case}`: {peers['camera_notes'][case]}",
            "",
            f"eye ({', '.join(_f(v) for v in cam['eye'])}), target "
            f"({', '.join(_f(v) for v in cam['target'])}), vertical fov {_f(cam['fov'])}°, "
            f"near/far {cam['near']:.4g} / {cam['far']:.4g}.",
            "",
        ]
        rows = [
            [name, f"{_f(e['median_ms'])} [{_f(e['min_ms'])}–{_f(e['max_ms'])}]",
             _f(e["fps"], 2), _ratio(e)]
            for name, e in per_tool.items() if "median_ms" in e
        ]  # fmt: skip
        head = "tool | median ms [min–max] | fps | ratio to obscurances, median [min–max]"
        L += [*md_table(head, rows, "llll"), ""]
    return L


def _ratio(e: dict) -> str:
    if "ratio_median" not in e:
        return "1 (reference)"
    return f"**{_f(e['ratio_median'], 2)}x** [{_f(e['ratio_min'], 2)}–{_f(e['ratio_max'], 2)}]"


def _peers_tools(peers: dict) -> list[str]:
    keys = ("obscurances", "moderngl", "pyvista", "vtk", "panda3d")
    rows = [
        [name, ", ".join(f"{k} {info[k]}" for k in keys if k in info),
         f"{info.get('gl_renderer')} / {info.get('gl_version')}", f"`{info.get('frame')}`"]
        for name, info in peers["tools"].items()
    ]  # fmt: skip
    head = "tool | versions | GL_RENDERER / GL_VERSION | frame"
    return ["### What each tool ran", "", *md_table(head, rows, "llll"), ""]


def _peers_notes(peers: dict) -> list[str]:
    L = []
    notes = []
    for name, info in peers["tools"].items():
        if "theme_multi_samples" in info:
            notes.append(
                f"`{name}`: `pv.global_theme.multi_samples` = {info['theme_multi_samples']} "
                f"(PyVista's default {info['theme_multi_samples_default']}), anti_aliasing "
                f"`{info['theme_anti_aliasing']}`; the {info['render_window']} reports "
                f"`GetMultiSamples()` = {info['render_window_multi_samples']}. `enable_ssao()` "
                "defaults: "
                + ", ".join(f"{k}={v}" for k, v in info["enable_ssao_defaults"].items())
                + " (radius and bias in world units)."
            )
        if "set_ambient_occlusion_returned" in info:
            notes.append(
                f"`{name}`: {info['display']}, `CommonFilters.setAmbientOcclusion()` "
                f"({info['ao_samples']} samples) returned "
                f"{info['set_ambient_occlusion_returned']}; "
                f"turning it on changed the image by {_f(info['ao_mean_abs_change_8bit'], 2)} "
                f"(mean absolute 8-bit difference), so the filter is drawn."
            )
    if "scene_diagonal" in peers:
        notes.append(
            f"The scene's bounding-box diagonal is {_f(peers['scene_diagonal'], 0)} world "
            "units, so PyVista's default SSAO radius is a tiny fraction of it: its AO is "
            "barely visible on this model. Its cost is set mainly by the kernel size; how "
            "much the radius changes it (through texture-cache locality) was not measured."
        )
    o = peers["tools"].get("obscurances")
    if o:
        notes.append(
            f"`obscurances`: default settings, bands enabled {o['bands_enabled']}, resolution "
            f"divisors {o['band_resolution_divisor']}, samples {o['band_samples']}, bleeding "
            f"{o['bleeding']}."
        )
    L += [f"- {n}" for n in notes]
    if peers["not_run"]:
        L += ["", "Could not run:", ""] + [f"- `{n['tool']}`: {n['why']}" for n in peers["not_run"]]
    else:
        L += ["", "Every tool ran."]
    return [*L, ""]


def peers_section(peers: dict) -> list[str]:
    """The peer run (benchmarks/bench_peers.py): per camera each tool's frame and its ratio."""
    return [*_peers_intro(peers), *_peers_tables(peers), *_peers_tools(peers), *_peers_notes(peers)]


def _case_table(cost: dict) -> list[str]:
    """ms per pass, frame, fps and memory of every full-size case, as a Markdown table."""
    rows = []
    for cid, e in cost["cases"].items():
        if e["sweep"] == "probe":
            continue
        mem = e.get("memory", {})
        hwm = mem.get("memory", {}).get("after_render", {}).get("VmHWM_kib")
        gpu = mem.get("gpu_bytes", {}).get("total")
        rows.append(
            [cid, f"{e['triangles']:,}", *(_f(e["pass_ms_median"][p]) for p in cost["passes"]),
             f"{_f(e['frame_ms_median'])} [{_f(e['frame_ms_min'])}–{_f(e['frame_ms_max'])}]",
             _f(e["fps"], 2), _f(hwm / 1024) if hwm else "–", _mib(gpu) if gpu else "–"]
        )  # fmt: skip
    head = ["case", "triangles", *cost["passes"]]
    head += ["frame ms [min–max]", "fps", "peak RSS MiB", "GPU-side MiB"]
    return md_table(head, rows, "l" * len(head))


def _cost_intro(cost: dict) -> list[str]:
    L = [
        "## Cost model (target 4)",
        "",
        *_produced_by(cost["command"]),
        f"Started {cost['started']}, {cost['rounds']} rounds x {cost['frames_per_round']} frames "
        f"per case, interleaved over all cases, after {_f(cost['warmup_s'])} s warm-up per "
        f"case; load average {cost['machine']['loadavg_start']} at the start, "
        f"{cost['machine']['loadavg_after_timing']} after the timing, "
        f"{cost['machine']['loadavg_end']} at the end. Medians of `Renderer.timings_ms` (wall "
        "clock per pass, each closed by `ctx.finish()`). Peak RSS is VmHWM of a fresh process "
        "that loads the scene and renders the case; GPU-side bytes are the renderer's "
        "textures, renderbuffers and buffers computed from their sizes and formats (on "
        "llvmpipe they live in that same process memory). Raw numbers: "
        "[bench/cost_model.json](bench/cost_model.json).",
        "",
        "![ms per pass, stacked, against resolution and triangles](img/perf_cost_model.png)",
        "",
        *_case_table(cost),
    ]
    return L


def _memory_table(cost: dict) -> list[str]:
    L = []
    owners: list[str] = []
    for e in cost["cases"].values():
        owners += [k for k in e.get("memory", {}).get("gpu_bytes", {}) if k not in owners]
    if owners:
        L += [
            "",
            "GPU-side bytes per case by owner (MiB; `scene_*` is the scene's material "
            "textures with mipmaps and its vertex/index buffers, the others are the renderer's "
            "passes' targets), and the RSS peak (VmHWM, MiB) of the fresh process after "
            "import / after loading the scene / after rendering:",
            "",
        ]
    stages = ("after_import", "after_load", "after_render")
    rows = [
        [cid, *(_mib(g.get(k, 0)) for k in owners),
         " / ".join(_f(m[k]["VmHWM_kib"] / 1024) for k in stages)]
        for cid, e in cost["cases"].items()
        if (g := e.get("memory", {}).get("gpu_bytes")) and (m := e.get("memory", {}).get("memory"))
    ]  # fmt: skip
    if owners:
        head = ["case", *owners, "VmHWM import / load / render"]
        L += md_table(head, rows, "l" * len(head))
    return L


def _probe_table(cost: dict) -> list[str]:
    L = []
    probes = [e for e in cost["cases"].values() if e["sweep"] == "probe"]
    if probes:
        full = {
            e["scene"]: e
            for e in cost["cases"].values()
            if tuple(e["size"]) == tuple(TRIANGLE_SIZE) and e["sweep"] != "probe"
        }
        L += [
            "",
            "Vertex probes: the G-buffer pass drawn with the camera of the full-size case it is "
            f"compared with into a {cost['probe_size'][0]}x{cost['probe_size'][1]} target (same "
            "aspect ratio, same frustum), which leaves vertex processing, primitive set-up and "
            "per-draw overhead (almost no pixels):",
            "",
        ]
        rows = []
        for e in probes:
            if f := full.get(e["scene"]):
                g, G = e["pass_ms_median"]["gbuffer"], f["pass_ms_median"]["gbuffer"]
                fid = next(k for k, v in cost["cases"].items() if v is f)
                rows.append([e["scene"], f"{e['triangles']:,}", _f(g), fid, _f(G),
                             f"{_f(100 * g / G, 0)} %"])  # fmt: skip
        size = f"{cost['probe_size'][0]}x{cost['probe_size'][1]}"
        head = f"scene | triangles | G-buffer at {size} ms | compared with | its G-buffer ms"
        L += md_table(f"{head} | probe share", rows, "l" * 6)
    return L


def _fit_table(cost: dict) -> list[str]:
    L = []
    fits = cost.get("fits", {})
    if any(k in fits for k in ("default", "sponza")):
        L += [
            "",
            "Least-squares fit over the resolution sweep, per pass: ms = fixed + "
            "per-megapixel x megapixels:",
            "",
        ]
        cols = [*cost["passes"], "frame"]
        rows = [
            [s, *(f"{_f(fits[s][p]['fixed_ms'])} + {_f(fits[s][p]['ms_per_megapixel'])}/MP"
                  for p in cols)]
            for s in ("default", "sponza") if s in fits
        ]  # fmt: skip
        L += md_table(["scene", *cols], rows, "l" * (len(cols) + 1))
    return L


def cost_sections(cost: dict) -> list[str]:
    """The cost model (benchmarks/cost_model.py): per case and pass, memory, probes, fits."""
    return [*_cost_intro(cost), *_memory_table(cost), *_probe_table(cost), *_fit_table(cost), ""]


def _sponza_case(cost: dict) -> dict | None:
    """The Sponza case at the triangle sweep's size (800x600), if the run had it."""
    at = ("sponza", "resolution", tuple(TRIANGLE_SIZE))
    cases = cost["cases"].values()
    return next((e for e in cases if (e["scene"], e["sweep"], tuple(e["size"])) == at), None)


def _sponza_passes(cost: dict, sp: dict) -> list[str]:
    L: list[str] = []
    pm = sp["pass_ms_median"]
    total = sum(pm.values())
    share = lambda x: f"{_f(100 * x / total, 0)} %"  # noqa: E731
    ranked = sorted(pm.items(), key=lambda kv: -kv[1])
    L += [
        f"**Sponza, {sp['size'][0]}x{sp['size'][1]}, default settings** (sum of per-pass "
        f"medians {_f(total)} ms, {_f(1000 / total, 2)} fps; the median of the per-frame "
        f"sums is {_f(sp['frame_ms_median'])} ms):",
        "",
        "- "
        + "; ".join(f"{p} {_f(v)} ms ({share(v)})" for p, v in pm.items())
        + f". Largest: {ranked[0][0]}, then {ranked[1][0]}, then {ranked[2][0]}.",
    ]
    d = cost["scenes"].get("sponza", {}).get("scene_diagonal_property_ms_median")
    if d is not None and "downsample" in pm:
        L += [
            f"- The `downsample` lap also holds CPU work done between the G-buffer and the "
            f"downsample draws: `Renderer.render` evaluates `Scene.diagonal` (from the "
            f"scene's bounding box, cached) every frame, {_f(d)} ms on Sponza measured "
            "alone in the same run"
            + "".join(
                f", {_f(cost['scenes'][k]['scene_diagonal_property_ms_median'])} ms on {k}"
                for k in cost["scenes"]
                if k.startswith("city_")
            )
            + "."
        ]
    return L


def _sponza_floor(cost: dict, sp: dict) -> list[str]:
    L: list[str] = []
    C = cost["cases"]
    probes = {e["scene"]: e for e in C.values() if e["sweep"] == "probe"}
    pm = sp["pass_ms_median"]
    g = pm["gbuffer"]
    if "sponza" in probes:
        v = probes["sponza"]["pass_ms_median"]["gbuffer"]
        L += [
            f"- Of the G-buffer, {_f(v)} ms is vertex processing and set-up (the same draw "
            f"into {cost['probe_size'][0]}x{cost['probe_size'][1]}) and about {_f(g - v)} ms "
            "rasterisation, the fragment shader and the two MRT "
            "writes. The vertex part does not shrink with resolution: at any image size "
            f"the frame cannot go above {_f(1000 / v, 1)} fps on this model, and with the "
            f"G-buffer alone not above {_f(1000 / g, 1)} fps at this size."
        ]
    floor = cost.get("floor")
    if floor and floor.get("case") in C:
        fl = floor["depth_only_ms_median"]
        budget = 1000 / cost["targets"]["fps"]
        pm_sum = sum(v for k, v in pm.items() if k != "gbuffer")
        L += [
            f"- The floor: the same scene and camera drawn into a depth buffer alone (no "
            f"colour target, an empty fragment shader, timed in the same rounds) took "
            f"{_f(fl)} ms, so no pipeline that rasterises this model at this size runs "
            f"above {_f(1000 / fl, 1)} fps here. Against the {_f(budget)} ms a frame has at "
            f"{_f(cost['targets']['fps'], 0)} fps that leaves {_f(budget - fl)} ms for the "
            f"G-buffer's attributes (now {_f(g - fl)} ms) and every image pass (now "
            f"{_f(pm_sum)} ms)."
        ]
    return L


def _sponza_fit(cost: dict) -> list[str]:
    f = cost.get("fits", {}).get("sponza")
    if not f:
        return []
    px = sum(f[p]["ms_per_megapixel"] for p in cost["passes"] if p != "gbuffer")
    fx = sum(f[p]["fixed_ms"] for p in cost["passes"] if p != "gbuffer")
    return [
        "- Against resolution (fit over the sweep) the frame is "
        f"{_f(f['frame']['fixed_ms'])} ms "
        f"fixed + {_f(f['frame']['ms_per_megapixel'])} ms per megapixel; the image "
        f"passes (everything after the G-buffer) are {_f(fx)} ms + {_f(px)} ms/MP, the "
        f"G-buffer {_f(f['gbuffer']['fixed_ms'])} ms + "
        f"{_f(f['gbuffer']['ms_per_megapixel'])} ms/MP."
    ]


def _triangle_lines(cost: dict) -> list[str]:
    fits = cost.get("fits", {})
    if "city_gbuffer" not in fits:
        return []
    tri = [e for e in cost["cases"].values() if e["sweep"] == "triangles"]
    img = [sum(v for k, v in e["pass_ms_median"].items() if k != "gbuffer") for e in tri]
    s = (
        f"- Against triangles (city at {tri[0]['size'][0]}x{tri[0]['size'][1]}, "
        f"{tri[0]['triangles']:,} to {tri[-1]['triangles']:,}): the G-buffer grows "
        f"{_f(fits['city_gbuffer']['ms_per_million_triangles'])} ms per million triangles"
    )
    if "city_probe_gbuffer" in fits:
        s += (
            f", of which the vertex probe accounts for "
            f"{_f(fits['city_probe_gbuffer']['ms_per_million_triangles'])} ms per million"
        )
    return [
        f"{s}; the image passes stay between {_f(min(img))} and {_f(max(img))} ms, as they "
        "read only pixels."
    ]


def _bench_lines(cost: dict) -> list[str]:
    bench = cost.get("target1_bench", {}).get("result")
    if not bench:
        return []
    laps = bench.get("pass_sum_ms_median")
    return [
        f"- Target 1 (`obscurances bench`, Sponza {bench['size'][0]}x{bench['size'][1]}): "
        f"{_f(bench['frame_ms_median'])} ms median frame = **{_f(bench['fps'], 2)} fps** "
        f"against the target of {_f(cost['targets']['fps'], 0)} fps "
        f"({'met' if bench['fps'] >= cost['targets']['fps'] else 'not met'}); a frame is "
        "`Renderer.render` and one `ctx.finish()`, as an application draws it"
        + (
            f" (the same passes timed one by one, a finish after each, sum to {_f(laps)} ms)."
            if laps
            else "."
        )
    ]


def _peer_frame_lines(peers: dict | None, sp: dict | None) -> list[str]:
    a = (peers or {}).get("cases", {}).get("interior", {}).get("obscurances")
    if not (sp and a and "median_ms" in a):
        return []
    faster = "faster" if a["median_ms"] < sp["frame_ms_median"] else "slower"
    return [
        "- The full frame without a `ctx.finish()` after every pass (`bench_peers.py`, "
        f"same camera, its own run) took {_f(a['median_ms'])} ms median, {faster} than "
        f"the {_f(sp['frame_ms_median'])} ms median frame here (each frame the sum of its "
        "per-pass laps). The two differ "
        "by the per-pass finishes (which can keep llvmpipe from overlapping one pass's "
        "rasterisation with the next one's set-up) and by the machine load of the two "
        "runs, so compare numbers within one run."
    ]


def _negative_fit_lines(cost: dict) -> list[str]:
    fits = cost.get("fits", {})
    neg = [
        f"{s}/{p}"
        for s in ("default", "sponza")
        for p, v in fits.get(s, {}).items()
        if v["fixed_ms"] < 0
    ]
    if not neg:
        return []
    return [
        "- Negative fixed terms in the fit ("
        + ", ".join(neg)
        + ") mean that those passes grow faster than the pixel count over the sweep (caches "
        "overflowing at the larger sizes) or that the run was noisy: read the fit as a "
        "per-megapixel slope, not as a model of small images."
    ]


def _limits() -> list[str]:
    return [
        "",
        "What limits the frame rate: llvmpipe runs the vertex stage on one thread and "
        "rasterises and shades in tiles on the available threads (see "
        "`../shared/docs/peer-measurements.md`, which found the vertex stage barely faster "
        "with a second llvmpipe thread), so a frame is the G-buffer's fixed vertex cost plus a "
        "pixel cost that every image pass shares in proportion to the pixels it writes and the "
        "texels it fetches. The levers are therefore the triangle count (vertex probe), the "
        "band resolutions and sample counts (per-megapixel terms) and not redrawing the "
        "G-buffer for a static camera. Timings on this shared machine drift with its load "
        "(recorded above for every run): trust ratios and shares within one interleaved run "
        "more than absolute milliseconds.",
        "",
    ]


def analysis(cost: dict | None, peers: dict | None) -> list[str]:
    """Where the time goes: the Sponza case's passes, floor and fit, the triangle sweep, the
    bench, the peer run's frame beside the laps, and what limits the frame rate."""
    L = ["## Where the time goes on llvmpipe", ""]
    if not cost:
        return [*L, "(run `benchmarks/cost_model.py` to fill this section)", ""]
    sp = _sponza_case(cost)
    if sp:
        L += [*_sponza_passes(cost, sp), *_sponza_floor(cost, sp), *_sponza_fit(cost)]
    L += [*_triangle_lines(cost), *_bench_lines(cost), *_peer_frame_lines(peers, sp)]
    return [*L, *_negative_fit_lines(cost), *_limits()]
