"""The screen-space AO family side by side (issue 22): every registered estimator and the Python
peers' own AO, on the nine scenes of the quality report, against the same ray-traced truth.

    python benchmarks/peers.py [--size 200x150] [--spp 64] [--scenes default,sponza,...]
        [--models DIR] [--cache DIR] [--rounds 3] [--peer-python PYTHON] [--no-python-peers]
        [--report-only]

Per scene (the G-buffer and camera of benchmarks/common.py, at ``--size``):

* references traced against the scene (the truth) and the height field (what one layer of
  depth can know), ``--spp`` rays a pixel, cached in ``--cache``: once with the default
  settings' transfer (for the estimators) and once with ``ao`` (for the Python peers, whose
  image is ambient occlusion of one radius, scored against the mid band's ``ao`` reference, and
  for our default's mid band at ``transfer ao`` beside them);
* every estimator of ``passes.ESTIMATORS``: ours at the defaults, each other estimator at the
  sample counts its source publishes (``EstimatorEntry.published_settings``) with every band,
  and at its best of a small sweep (screen radius x 0.75, 1, 1.5; falloff own and transfer where
  it reads one), every row drawing all three bands from the depth buffer;
* PyVista/VTK's ``enable_ssao()`` and Panda3D's ``CommonFilters.setAmbientOcclusion()``, drawn in
  worker processes of the peer environment (``benchmarks/peers_env.sh``) at the same camera and
  size, white, ambient light only, so that their image over the same image without AO is their
  occlusion; at their defaults and over a sweep of radius (and bias, or Panda3D's strength);
* MAE, SSIM and bias of the combined map against both references; frame times interleaved
  round by round (ours in this process with ``obscurances.timing``, the peers' in their workers
  with the same core), on the same machine.

Writes docs/bench/peer_quality.json, docs/img/peers_pareto.png and docs/peers.md.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_peers import panda_frame, panda_mesh, panda_window, vtk_frame
from common import BUILTIN, MODELS, MODELS_DIR, REFERENCE_CACHE, load
from toolkit import (
    BENCH,
    IMG,
    ROOT,
    finished,
    fmt,
    log,
    md_table,
    provenance,
    read_json,
    write_json,
)

JSON = BENCH / "peer_quality.json"
DOC = ROOT / "docs" / "peers.md"
FIGURE = IMG / "peers_pareto.png"
# The traces peers.py scores against (estimators.references), in files of their own.
PEER_MAPS = ("obscurance", "mid")
PEER_FILE = "peers-{name}-{kind}-{spp}-{key}-bands.npz"
DEFAULT = "horizon (default)"
# The Python peers draw one AO of one radius: they are scored against one band's reference
# traced with the ao transfer, the mid band's (the combined ao map multiplies three reaches, and
# the low band's, a quarter of the diagonal, closes every direction inside an interior: black
# where any single radius sees light), beside our default's mid band at transfer ao.
AO_ROW = f"{DEFAULT}, mid band, transfer ao"
RADII = (0.75, 1.0, 1.5)  # the estimators' sweep of the screen radius (x projected d_max)
COUNTS = (0.5, 1.0, 2.0)  # and of their published sample counts
# The Python peers' sweeps: radius in scene diagonals (PyVista's is in world units, its
# default 0.5), bias in world units; Panda3D's radius and strength are its shader's own units.
VTK_RADII = (0.005, 0.01, 0.02, 0.05, 0.1)
VTK_BIASES = (0.0005, 0.005)  # x diagonal
PANDA_RADII = (0.01, 0.02, 0.05, 0.1, 0.2)
PANDA_STRENGTHS = (0.01, 0.05)


# ================================================================================ workers
class _VTKAO:
    """PyVista's enable_ssao() on a white mesh lit by ambient light alone (EGL, no window)."""

    def __init__(self, msg: dict):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        import inspect

        import pyvista as pv
        import vtk

        pv.global_theme.multi_samples = 0  # no MSAA: pixels comparable with a G-buffer's
        pv.global_theme.anti_aliasing = None
        data = np.load(msg["mesh"])
        mesh = pv.PolyData.from_regular_faces(data["positions"], data["faces"].astype(np.int64))
        w, h = msg["size"]
        self.pl = pv.Plotter(off_screen=True, window_size=[w, h])
        self.pl.set_background("black")
        self.pl.add_mesh(mesh, color="white", ambient=1.0, diffuse=0.0, specular=0.0)
        self.pl.show(auto_close=False)  # before the camera: show() resets an unset camera
        cam = msg["camera"]
        c = self.pl.renderer.GetActiveCamera()
        c.SetPosition(*cam["eye"])
        c.SetFocalPoint(*cam["target"])
        c.SetViewUp(*cam["up"])
        c.SetViewAngle(cam["fov"])  # vertical, as obscurances'
        c.SetClippingRange(cam["near"], cam["far"])
        self.ssao = False
        sig = inspect.signature(pv.Plotter.enable_ssao)
        self.defaults = {k: p.default for k, p in sig.parameters.items() if k != "self"}
        self.info = {
            "pyvista": pv.__version__,
            "vtk": vtk.vtkVersion.GetVTKVersion(),
            "enable_ssao_defaults": self.defaults,
        }

    def set(self, params: dict | None) -> None:
        if self.ssao:
            self.pl.disable_ssao()
            self.ssao = False
        if params is not None:
            self.pl.enable_ssao(**params)
            self.ssao = True

    def frame(self) -> None:
        vtk_frame(self.pl.render_window)

    def image(self) -> np.ndarray:
        self.frame()
        return self.pl.screenshot(return_img=True)[..., :3].astype(np.float32).mean(axis=2) / 255


class _PandaAO:
    """Panda3D's CommonFilters.setAmbientOcclusion() on a white mesh lit by ambient light alone
    (GLX on an Xvfb display: its Cg shaders are refused on headless EGL, peer-measurements)."""

    def __init__(self, msg: dict):
        import math

        w, h = msg["size"]
        self.base = base = panda_window((w, h))
        import panda3d
        from direct.filter.CommonFilters import CommonFilters
        from panda3d.core import AmbientLight, Point3, Vec3

        base.setBackgroundColor(0, 0, 0, 1)
        panda_mesh(base, msg["mesh"])
        amb = AmbientLight("ambient")
        amb.setColor((1, 1, 1, 1))
        base.render.setLight(base.render.attachNewNode(amb))
        base.render.setShaderAuto()
        self.filters = CommonFilters(base.win, base.cam)
        cam = msg["camera"]
        base.camera.setPos(*cam["eye"])
        base.camera.lookAt(Point3(*cam["target"]), Vec3(*cam["up"]))
        vfov = cam["fov"]
        hfov = math.degrees(2 * math.atan(math.tan(math.radians(vfov) / 2) * w / h))
        base.camLens.setFov(hfov, vfov)
        base.camLens.setNearFar(cam["near"], cam["far"])
        self.defaults = {"numsamples": 16, "radius": 0.05, "amount": 2.0, "strength": 0.01}
        self.info = {"panda3d": panda3d.__version__, "ao_defaults": self.defaults}

    def set(self, params: dict | None) -> None:
        self.filters.delAmbientOcclusion()
        if params is not None and not self.filters.setAmbientOcclusion(**params):
            raise RuntimeError(f"setAmbientOcclusion({params}) refused")

    def frame(self) -> None:
        panda_frame(self.base)

    def image(self) -> np.ndarray:
        self.base.graphicsEngine.renderFrame()
        self.base.graphicsEngine.renderFrame()
        tex = self.base.win.getScreenshot()
        h, w = tex.getYSize(), tex.getXSize()
        rgb = np.frombuffer(bytes(tex.getRamImageAs("RGB")), np.uint8).reshape(h, w, 3)
        return np.flipud(rgb).astype(np.float32).mean(axis=2) / 255  # Panda: bottom row first


def _serve(tool_cls) -> None:
    """A worker: JSON lines in (setup, image, frames, quit), JSON lines out; the libraries'
    prints go to stderr."""
    from bench_peers import timing

    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    tool = None
    for line in sys.stdin:
        msg = json.loads(line)
        try:
            if msg["cmd"] == "setup":
                tool = tool_cls(msg)
                reply = {"info": tool.info, "defaults": tool.defaults}
            elif msg["cmd"] == "image":
                tool.set(msg["params"])
                np.save(msg["path"], tool.image())
                reply = {}
            elif msg["cmd"] == "frames":
                tool.set(msg["params"])
                timing.warm_up(tool.frame, msg["warmup"])
                reply = {"ms": timing.frame_times(tool.frame, msg["k"])}
            else:
                proto.write("{}\n")
                break
        except Exception as exc:  # reported to the driver, which records it
            reply = {"error": f"{type(exc).__name__}: {exc}"}
        proto.write(json.dumps(reply) + "\n")
    proto.flush()


WORKERS = {"vtk": _VTKAO, "panda": _PandaAO}


# ================================================================================ driver
def score(o: np.ndarray, refs: dict, mask: np.ndarray, band: str = "obscurance") -> dict:
    """MAE, SSIM, bias... of map ``o`` against each reference's ``band`` (the combined map, or
    one band's) over ``mask``."""
    from obscurances.compare import map_metrics

    return {k: map_metrics(o, r[band], mask) for k, r in refs.items()}


def _scaled(settings, entry, k: float):
    """``settings`` with the entry's published counts (samples, or steps) scaled by ``k``."""
    from obscurances.settings import BANDS

    key = "samples" if "samples" in entry.published else "steps"
    n = max(1, round(entry.published[key] * k))
    for b in BANDS:
        settings = settings.replace_band(b, **{key: n})
    return settings, f"{key} {n}"


def estimator_rows() -> list[dict]:
    """Our default, the other estimators at the defaults, the peers at their published counts
    and over the sweep. Every row but ours draws all bands from the depth buffer."""
    from obscurances import SSOSettings
    from obscurances.passes import ESTIMATORS
    from obscurances.settings import BANDS, Falloff

    base = SSOSettings()
    screen = base.replace(low_source="screen")
    rows = [
        {
            "method": DEFAULT,
            "estimator": base.estimator.name.lower(),
            "role": "default",
            "settings": base,
        }
    ]
    for name, e in ESTIMATORS.items():
        if name == rows[0]["estimator"]:
            continue
        if not e.published:  # one of ours: at the defaults
            rows.append(
                {
                    "method": f"{name} (defaults)",
                    "estimator": name,
                    "role": "defaults",
                    "settings": screen.replace(estimator=e.estimator),
                }
            )
            continue
        published = e.published_settings(screen)
        rows.append(
            {
                "method": f"{name} (published)",
                "estimator": name,
                "role": "published",
                "settings": published,
            }
        )
        falloffs = list(Falloff) if "falloff" in e.knobs() else [Falloff.OWN]
        for k in COUNTS:
            counted, count = _scaled(published, e, k)
            for r in RADII:
                for f in falloffs:
                    s = counted.replace(falloff=f)
                    for b in BANDS:
                        s = s.replace_band(b, radius=r)
                    label = f"{name} {count}, radius {r:g}, falloff {f.name.lower()}"
                    rows.append(
                        {"method": label, "estimator": name, "role": "sweep", "settings": s}
                    )
    return rows


def _mesh_file(scene, folder: Path) -> Path:
    from bench_peers import write_mesh

    path = folder / "mesh.npz"
    write_mesh(scene, path)
    return path


def python_peers(scene, camera, size, mask, refs_ao, args, display, folder: Path):
    """PyVista's and Panda3D's AO at their defaults and over their sweeps, scored against the
    ``ao`` references. Returns the rows (a ``not_run`` row with the reason for a peer that could
    not draw) and the live workers by peer, for the timing."""
    from bench_peers import ToolError, Worker, camera_dict

    mesh = _mesh_file(scene, folder)
    d = scene.diagonal
    sweeps = {
        "vtk": [{"radius": r * d, "bias": b * d} for r in VTK_RADII for b in VTK_BIASES],
        "panda": [{"radius": r, "strength": s} for r in PANDA_RADII for s in PANDA_STRENGTHS],
    }
    rows, workers = [], {}
    for kind, peer in (("vtk", "pyvista"), ("panda", "panda3d")):
        if kind == "panda" and display is None:
            why = "no X display (Xvfb) for Panda3D's GLX window"
            rows.append({"method": peer, "peer": peer, "role": "not_run", "why": why})
            continue
        env = dict(os.environ, **({"DISPLAY": display} if display else {}))
        argv = [str(args.peer_python), str(Path(__file__).resolve()), "--worker", kind]
        worker = Worker(kind, argv, env, folder / f"{kind}.log")
        try:
            setup = worker.request(
                {
                    "cmd": "setup",
                    "mesh": str(mesh),
                    "size": list(size),
                    "camera": camera_dict(camera),
                }
            )
            found = []
            for i, params in enumerate([None, {}, *sweeps[kind]]):
                path = folder / f"{kind}-{i}.npy"
                worker.request({"cmd": "image", "params": params, "path": str(path)})
                found.append((params, np.load(path)))
        except ToolError as exc:
            worker.close()
            rows.append({"method": peer, "peer": peer, "role": "not_run", "why": str(exc)})
            continue
        plain = found[0][1]
        seen = mask & (plain > 1e-3)  # covered in both
        scored = []
        for params, image in found[1:]:
            ao = np.where(seen, np.clip(image / np.maximum(plain, 1e-3), 0.0, 1.0), 1.0)
            scored.append((params, score(ao.astype(np.float32), refs_ao, seen, "mid")))
        best = min(scored, key=lambda f: f[1]["scene"]["mae"])  # defaults or a sweep point
        coverage = float(seen.sum() / max(mask.sum(), 1))
        for role, (params, metrics) in (("defaults", scored[0]), ("best", best)):
            row = {"method": f"{peer} ({role})", "peer": peer, "role": role, **metrics}
            row["params"] = params or setup["defaults"]
            row["coverage"] = coverage
            rows.append(row)
        rows[-2]["info"] = setup["info"]
        rows += [
            {"method": f"{peer} {p}", "peer": peer, "role": "sweep", "params": p, **m}
            for p, m in scored[1:]
        ]
        workers[peer] = worker
    return rows, workers


def time_everything(renderer, camera, size, rows, peer_rows, workers, rounds: int) -> None:
    """Frame times, interleaved round by round: our rows (whole frames, toolkit's loop), then
    each Python peer at its defaults and its best (their workers, the same timing core)."""
    from toolkit import interleaved_frames

    ours = {r["method"]: r["settings"] for r in rows}
    timed = [r for r in peer_rows if r["role"] in ("defaults", "best") and r["peer"] in workers]
    ms: dict[str, list[float]] = {k: [] for k in (*ours, *(r["method"] for r in timed))}
    for _ in range(rounds):
        for k, v in interleaved_frames(renderer, camera, ours, size, 1, frames=2).items():
            ms[k].append(v)
        for r in timed:
            params = r["params"] if r["role"] == "best" else {}
            msg = {"cmd": "frames", "params": params, "k": 2, "warmup": 0.3}
            ms[r["method"]] += workers[r["peer"]].request(msg)["ms"]
    for r in [*rows, *timed]:
        r["frame_ms"] = float(np.median(ms[r["method"]]))


def run_scene(name: str, args, display) -> dict:
    from estimators import references

    from obscurances import Renderer, SSOSettings

    scene, camera = load(name, args.models, args.size)
    renderer = Renderer()
    renderer.set_scene(scene)
    base = SSOSettings()
    renderer.render(camera, base, args.size)
    maps = renderer.read_maps(base)
    refs = references(name, scene, maps, args.spp, args.cache, base, PEER_MAPS, PEER_FILE)
    ao_base = base.replace(transfer="ao")
    refs_ao = references(name, scene, maps, args.spp, args.cache, ao_base, PEER_MAPS, PEER_FILE)
    mask = maps.mask & refs["scene"]["mask"]
    rows = estimator_rows()
    rows.append({"method": AO_ROW, "estimator": None, "role": "ao", "settings": ao_base})
    for r in rows:
        s = r["settings"].validate()
        renderer.render(camera, s, args.size)
        m = renderer.read_maps(s)
        if r["role"] == "ao":
            r.update(score(m.mid, refs_ao, mask, "mid"))
        else:
            r.update(score(m.obscurance, refs, mask))
    log(f"{name}: {len(rows)} configurations scored")
    peer_rows, workers = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        if args.python_peers:
            peer_rows, workers = python_peers(
                scene, camera, args.size, mask, refs_ao, args, display, Path(tmp)
            )
        try:
            time_everything(renderer, camera, args.size, rows, peer_rows, workers, args.rounds)
        finally:
            for w in workers.values():
                w.close()
    gl = renderer.ctx.info["GL_RENDERER"]
    renderer.release()
    for r in rows:
        changes = {
            k: v for k, v in r.pop("settings").to_dict().items() if v != base.to_dict().get(k)
        }
        r["changes"] = changes
    hf = {
        "heightfield_vs_scene": score(
            refs["heightfield"]["obscurance"], {"scene": refs["scene"]}, mask
        )["scene"]
    }
    return {
        "methods": rows + peer_rows,
        "pixels": int(mask.sum()),
        "diagonal": scene.diagonal,
        "gl_renderer": gl,
        **hf,
    }


def retime(data: dict, args) -> None:
    """Our rows' frame times again, ``args.retime`` rounds interleaved (the scores stay): a
    longer measurement where a loaded machine made the first one noisy. The Python peers keep
    the times of the full run (their workers are not restarted)."""
    from toolkit import interleaved_frames

    from obscurances import Renderer, SSOSettings

    for name, rec in data["scenes"].items():
        scene, camera = load(name, args.models, args.size)
        renderer = Renderer()
        renderer.set_scene(scene)
        configs = {r["method"]: r["settings"] for r in estimator_rows()}
        configs[AO_ROW] = SSOSettings(transfer="ao")
        ms = interleaved_frames(renderer, camera, configs, args.size, args.retime, frames=2)
        renderer.release()
        for r in rec["methods"]:
            if r["method"] in ms:
                r["frame_ms"], r["frame_rounds"] = ms[r["method"]], args.retime
        log(f"{name}: {len(ms)} configurations retimed over {args.retime} rounds")
    data["retimed"] = {"rounds": args.retime, **provenance()}


# ================================================================================ report
def _mae(r: dict, kind: str = "scene") -> float:
    return r[kind]["mae"]


def best_rows(rows: list[dict]) -> dict[str, dict]:
    """Per peer estimator, its row of least error against the scene among its published and
    sweep rows; per Python peer, its "best" row."""
    out: dict[str, dict] = {}
    for r in rows:
        key = r.get("estimator") or r.get("peer")
        if r["role"] in ("published", "sweep") and "scene" in r:
            if key not in out or _mae(r) < _mae(out[key]):
                out[key] = r
        elif r["role"] == "best":
            out[key] = r
    return out


def beaten(rec: dict) -> dict[str, list[str]]:
    """Per peer (estimator or Python peer), the rows of it both faster than our default and
    closer to the scene reference (the Python peers against our default's mid band at transfer
    ao, on the mid band's ao reference)."""
    by = {r["method"]: r for r in rec["methods"]}
    ours, ours_ao = by[DEFAULT], by[AO_ROW]
    out: dict[str, list[str]] = {}
    for r in rec["methods"]:
        ours_too = r["role"] in ("default", "ao") or (r["role"] == "defaults" and not r.get("peer"))
        if "scene" not in r or "frame_ms" not in r or ours_too:  # paper, hemisphere: ours
            continue
        base = ours_ao if r.get("peer") else ours
        key = r.get("estimator") or r["peer"]
        if r["frame_ms"] < base["frame_ms"] and _mae(r) < _mae(base):
            out.setdefault(key, []).append(r["method"])
    return out


def _defaults(scenes: dict, peer: str) -> str:
    """A Python peer's default parameters as its worker read them (the first scene's)."""
    for rec in scenes.values():
        for r in rec["methods"]:
            if r["method"] == f"{peer} (defaults)":
                return ", ".join(f"{k} {v}" for k, v in r["params"].items())
    return "not recorded"


def _rounds(data: dict) -> str:
    again = data.get("retimed")
    text = f"{data['rounds']} rounds of 2 frames"
    if again:
        text = (
            f"ours retimed over {again['rounds']} rounds of 2 frames ({again['date']}, load "
            f"average {again['machine']['loadavg_start'][0]} at its start), the Python peers' "
            f"from the full run's {data['rounds']} rounds"
        )
    return text


def _row(r: dict, ours_ms: float) -> list[str]:
    sc, hf = r["scene"], r["heightfield"]
    ms = r.get("frame_ms")
    return [
        r["method"],
        fmt(ms, 1),
        f"{ms / ours_ms:.2f}x" if ms else "–",
        fmt(sc["mae"], 3),
        fmt(sc["ssim"], 2),
        f"{sc['bias']:+.3f}",
        fmt(hf["mae"], 3),
        fmt(hf["ssim"], 2),
        f"{hf['bias']:+.3f}",
    ]


HEAD = [
    "method",
    "ms",
    "cost",
    "MAE scene",
    "SSIM scene",
    "bias scene",
    "MAE hf",
    "SSIM hf",
    "bias hf",
]


def _intro(data: dict) -> list[str]:
    """The document's title and how every number of it was made."""
    scenes = data["scenes"]
    m = data["machine"]
    lines = [
        "# The screen-space AO family side by side",
        "",
        "Written by `python benchmarks/peers.py` from docs/bench/peer_quality.json "
        f"({data['date']}; {m.get('cpus')} CPUs, {m.get('platform')}, GL "
        f"{next(iter(scenes.values())).get('gl_renderer', 'renderer not recorded')}; load "
        f"average {m.get('loadavg_start', ['?'])[0]} at the start, "
        f"{m.get('loadavg_end', ['?'])[0]} at the end): "
        f"{len(scenes)} scenes of the quality report at {data['size'][0]}x{data['size'][1]}, "
        f"references of {data['spp']} rays a pixel traced against the scene (the truth) and "
        "against the height field (*hf*: what one layer of depth can know). Every estimator of "
        "the registry (`passes.ESTIMATORS`) draws the three bands of the default settings; the "
        "peers at the sample counts their sources publish (*published*) and over a sweep of "
        f"their counts (x {', '.join(f'{k:g}' for k in COUNTS)}), screen radius "
        f"(x {', '.join(f'{r:g}' for r in RADII)}) and falloff (own, the band's transfer, where "
        "the method reads one), *best* being the sweep point closest to the scene. PyVista and "
        "Panda3D draw the same mesh and camera, white, ambient light only; their image over "
        "the same image without AO is their occlusion, one radius of ambient occlusion, scored "
        "against the mid band's reference traced with the `ao` transfer (d_max "
        f"{data['mid_dmax']:g} x the diagonal), beside our default's mid band at `--transfer "
        "ao` (the combined ao map multiplies three reaches; the low band's closes every "
        "direction inside an interior, black where any single radius sees light; that row's "
        "time is our whole frame). Frame times: medians of "
        "whole frames drawn interleaved round by round with every other configuration on this "
        "machine (2-core llvmpipe; the Python peers' in their own processes), "
        f"{_rounds(data)}; *cost* is the ratio to our default on the same scene. Every sweep "
        "point is in the JSON.",
        "",
        "## The bars",
        "",
    ]
    return lines


def _bars(scenes: dict, peers: list[str]) -> list[str]:
    """The bar (faster and closer on at most one scene a peer) and how far to trust a time."""
    lines: list[str] = []
    rows = []
    for peer in peers:
        wins = [s for s, rec in scenes.items() if peer in beaten(rec)]
        rows.append([peer, str(len(wins)), ", ".join(wins) or "–", "✓" if len(wins) <= 1 else "✗"])
    lines += [
        "Scenes on which some configuration of a peer is both faster than our default and "
        "closer to the scene reference (the Python peers against our default's mid band at "
        "transfer ao, on the mid band's ao reference); "
        "the bar: at most one scene per peer.",
        "",
        *md_table(["peer", "scenes", "which", "bar"], rows, "lrll"),
        "",
    ]
    same = []
    for scene, rec in scenes.items():
        by = {r["method"]: r for r in rec["methods"]}
        a, b = by[DEFAULT]["frame_ms"], by[AO_ROW]["frame_ms"]
        same.append([scene, fmt(a, 1), fmt(b, 1), f"{b / a:.2f}"])
    lines += [
        "How far to trust a time: our default and the same frame at `--transfer ao` do the "
        "same work (only the transfer's constant differs), timed as two configurations of the "
        "same interleaved run.",
        "",
        *md_table(["scene", "default ms", "same frame at transfer ao, ms", "ratio"], same),
        "",
    ]
    return lines


def _python_peers(scenes: dict) -> list[str]:
    """PyVista and Panda3D against the mid band's ao reference, and the peers not run."""
    lines: list[str] = []
    lines += ["## PyVista and Panda3D against the reference (mid band, transfer ao)", ""]
    prow = []
    for scene, rec in scenes.items():
        by = {r["method"]: r for r in rec["methods"]}
        cells = [scene, fmt(_mae(by[AO_ROW]), 3)]
        for peer in ("pyvista", "panda3d"):
            for role in ("defaults", "best"):
                r = by.get(f"{peer} ({role})")
                cells.append(fmt(_mae(r), 3) if r else "not run")
        prow.append(cells)
    lines += [
        "MAE against the scene reference of the mid band traced with the `ao` transfer. "
        "The sweeps: PyVista's `enable_ssao(radius, bias)` with radius "
        f"{', '.join(f'{r:g}' for r in VTK_RADII)} and bias "
        f"{', '.join(f'{b:g}' for b in VTK_BIASES)}, both x the scene's diagonal (its defaults, "
        f"in world units: {_defaults(scenes, 'pyvista')}); Panda3D's "
        f"`setAmbientOcclusion(radius, strength)` with radius "
        f"{', '.join(f'{r:g}' for r in PANDA_RADII)} and strength "
        f"{', '.join(f'{v:g}' for v in PANDA_STRENGTHS)} (its defaults: "
        f"{_defaults(scenes, 'panda3d')}). *best*: the point of least scene MAE, defaults "
        "included; every point is in the JSON.",
        "",
        *md_table(
            [
                "scene",
                "ours (mid, ao)",
                "PyVista defaults",
                "PyVista best",
                "Panda3D defaults",
                "Panda3D best",
            ],
            prow,
        ),
        "",
    ]
    why = {
        r["peer"]: r["why"]
        for rec in scenes.values()
        for r in rec["methods"]
        if r["role"] == "not_run"
    }
    for peer, text in why.items():
        lines += [f"{peer} did not run: {text}", ""]
    lines += [
        "Open3D was not run: benchmarks/peers_env.sh does not install it (its Filament renderer "
        "needs Vulkan on lavapipe and libusb on this machine, and it offers AO only as on/off; "
        "see ../shared/docs/peer-measurements.md).",
        "",
    ]
    return lines


def _equal_time(scenes: dict) -> list[str]:
    """Each peer at our default's frame time and at its best, and the figure."""
    lines: list[str] = []
    lines += ["## Equal-time quality and equal-quality speed", ""]
    eq = []
    for scene, rec in scenes.items():
        by = {r["method"]: r for r in rec["methods"]}
        for peer, b in best_rows(rec["methods"]).items():
            ours = by[AO_ROW] if b.get("peer") else by[DEFAULT]
            own = [
                r
                for r in rec["methods"]
                if (r.get("estimator") or r.get("peer")) == peer
                and "scene" in r
                and "frame_ms" in r
            ]
            within = [r for r in own if r["frame_ms"] <= ours["frame_ms"]]
            at_time = min((_mae(r) for r in within), default=None)
            ratio = b["frame_ms"] / ours["frame_ms"] if "frame_ms" in b else None
            eq.append(
                [
                    scene,
                    peer,
                    fmt(_mae(ours), 3),
                    fmt(at_time, 3),
                    fmt(_mae(b), 3),
                    f"{ratio:.2f}x" if ratio else "–",
                ]
            )
    lines += [
        "*At our time*: the peer's least scene MAE among its configurations no slower than our "
        "default's frame (– none is). *At its best*: its least scene MAE at any cost, and the "
        "time it takes there over our default's (above 1: our default is that much faster).",
        "",
        *md_table(
            [
                "scene",
                "peer",
                "ours MAE",
                "peer at our time",
                "peer at its best",
                "its time / ours",
            ],
            eq,
        ),
        "",
        "## Error against frame time",
        "",
        "![scene MAE against frame time, per scene](img/peers_pareto.png)",
        "",
        "## Per scene",
        "",
    ]
    return lines


def _per_scene(scenes: dict) -> list[str]:
    """One table a scene: every row shown with its errors and cost."""
    lines: list[str] = []
    for scene, rec in scenes.items():
        by = {r["method"]: r for r in rec["methods"]}
        ours_ms = by[DEFAULT]["frame_ms"]
        shown = [
            r for r in rec["methods"] if r["role"] in ("default", "defaults", "published", "ao")
        ]
        shown += [
            {**b, "method": f"{b['method']} *(best)*"} if b["role"] == "sweep" else b
            for b in best_rows(rec["methods"]).values()
            if "heightfield" in b
        ]
        shown += [r for r in rec["methods"] if r.get("peer") and r["role"] == "defaults"]
        hfs = rec["heightfield_vs_scene"]
        lines += [
            f"**{scene}** ({rec['pixels']} pixels; the height field against the scene: MAE "
            f"{fmt(hfs['mae'], 3)}, bias {hfs['bias']:+.3f})",
            "",
            *md_table(HEAD, [_row(r, ours_ms) for r in shown]),
            "",
        ]
    return lines


def report(data: dict) -> list[str]:
    """docs/peers.md from peer_quality.json's record."""
    scenes = data["scenes"]
    peers = sorted({k for rec in scenes.values() for k in best_rows(rec["methods"])})
    return [
        *_intro(data),
        *_bars(scenes, peers),
        *_python_peers(scenes),
        *_equal_time(scenes),
        *_per_scene(scenes),
    ]


def plot(data: dict, path: Path) -> None:
    from toolkit import figure, save_figure

    scenes = data["scenes"]
    fig = figure(12, 10.5)
    axes = fig.subplots(3, 3).ravel()
    colours = {}
    for ax, (scene, rec) in zip(axes, scenes.items(), strict=False):
        for r in rec["methods"]:
            if "frame_ms" not in r or "scene" not in r:
                continue
            key = r.get("estimator") or r.get("peer") or "ours (mid band, ao)"
            colour = colours.setdefault(key, f"C{len(colours) % 10}")
            marker = {"default": "*", "ao": "*", "sweep": "."}.get(r["role"], "o")
            size = 140 if marker == "*" else 28
            face = "none" if r.get("peer") or r["role"] == "ao" else colour
            ax.scatter(
                r["frame_ms"], _mae(r), s=size, marker=marker, c=face, edgecolors=colour, label=key
            )
        ax.set_title(f"{scene} (hollow: mid band vs its ao reference)", fontsize=8)
        ax.set_xlabel("frame ms", fontsize=8)
        ax.set_ylabel("MAE vs scene", fontsize=8)
        ax.tick_params(labelsize=7)
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=False))
    fig.legend(unique.values(), unique.keys(), loc="outside lower center", ncols=5, fontsize=8)
    save_figure(fig, path)


# ================================================================================ main
def main(argv=None) -> int:
    from bench_peers import DEFAULT_PEER_PYTHON, start_xvfb

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", choices=sorted(WORKERS), help=argparse.SUPPRESS)
    ap.add_argument(
        "--size", type=lambda t: tuple(int(v) for v in t.split("x")), default=(200, 150)
    )
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--scenes", default=",".join((*BUILTIN, *MODELS)))
    ap.add_argument("--models", type=Path, default=MODELS_DIR)
    ap.add_argument("--cache", type=Path, default=REFERENCE_CACHE)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--peer-python", type=Path, default=DEFAULT_PEER_PYTHON)
    ap.add_argument("--no-python-peers", dest="python_peers", action="store_false")
    ap.add_argument("--report-only", action="store_true", help="rewrite the doc from the JSON")
    ap.add_argument("--retime", type=int, default=0, help="time our rows again over N rounds")
    ap.add_argument("--json", type=Path, default=JSON)
    args = ap.parse_args(argv)
    if args.worker:
        _serve(WORKERS[args.worker])
        return 0
    if not (args.report_only or args.retime):
        xvfb, display, why = start_xvfb() if args.python_peers else (None, None, None)
        if why:
            log(f"Panda3D will not run: {why}")
        try:
            scenes = {}
            for name in args.scenes.split(","):
                scenes[name] = run_scene(name, args, display)
        finally:
            if xvfb is not None:
                xvfb.terminate()
                xvfb.wait()
        from obscurances import SSOSettings

        data = provenance(size=list(args.size), spp=args.spp, rounds=args.rounds, scenes=scenes)
        data["mid_dmax"] = SSOSettings().mid.dmax
        data["date"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        write_json(args.json, finished(data), indent=None, digits=4)  # 71 rows a scene
    data = read_json(args.json)
    if args.retime:
        retime(data, args)
        write_json(args.json, finished(data), indent=None, digits=4)
    plot(data, FIGURE)
    DOC.write_text("\n".join(report(data)) + "\n")
    log(f"wrote {DOC.relative_to(ROOT)} and {FIGURE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
