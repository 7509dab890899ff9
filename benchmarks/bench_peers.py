"""obscurances against its peers, in one interleaved run (issue 4, target 3).

    python benchmarks/bench_peers.py [--model PATH] [--size 800x600] [--rounds 6] [--frames 3]
        [--warmup 1] [--json docs/bench/peers.json] [--peer-python PYTHON] [--no-panda]
        [--shots DIR] [--write-doc]

Tools, all on the same mesh, camera and image size:

* ``obscurances`` (A): :meth:`Renderer.render` with the default :class:`SSOSettings` (three
  bands, colour bleeding), ``timing=False, keep_bands=False``, then ``ctx.finish()``; the G-buffer
  is redrawn every frame. It runs in this process.
* ``pyvista_ssao`` (B): PyVista's ``enable_ssao()`` with its defaults, once with PyVista's default
  MSAA and once with MSAA off; one frame is ``render_window.Render()`` +
  ``WaitForCompletion()`` on ``vtkEGLRenderWindow``.
* ``panda3d_ao`` (C): Panda3D's ``CommonFilters.setAmbientOcclusion()`` (16 samples, its default)
  in a GLX window on an Xvfb server this script starts; one frame is ``renderFrame()`` +
  ``win.getScreenshot()`` (the readback is what closes the frame).

Each peer lives in a long-lived worker process (PyVista/VTK and Panda3D in the peer
environment that ``benchmarks/peers_env.sh`` makes, ``--peer-python``; default
``../peervenv/bin/python`` beside the repository, or $OBSCURANCES_PEER_PYTHON) that this
script drives over a pipe with one JSON line per command ("set the camera", "render k frames and
report per-frame ms"), so that the tools alternate A B C A B C ... without process start-up in the
timings. Every tool is warmed up for ``--warmup`` seconds on every camera first. Two cameras: the
interior view of the README (``--eye/--target/--fov``) and the auto-framed default camera.

The mesh every tool gets is the one :func:`obscurances.loaders.load_scene` read through trimesh
(world-space positions after the glTF node transforms, one array for all parts). A tool that
cannot run is recorded under ``not_run`` with the reason.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import select
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

from toolkit import CAMERAS, ROOT, SPONZA, git_state, loadavg, machine, shown

from obscurances.parsing import parse_size, parse_vec3

DEFAULT_MODEL = SPONZA
DEFAULT_PEER_PYTHON = Path(
    os.environ.get("OBSCURANCES_PEER_PYTHON") or ROOT.parent / "peervenv" / "bin" / "python"
)
INTERIOR = CAMERAS["sponza"]  # the README's interior view
TARGET_RATIO = 10.0  # issue 4, target 3: >= 10x faster per frame than PyVista's enable_ssao()
WORKER_TIMEOUT_S = 900.0


def _load_timing():
    """obscurances.timing, the one timing core. The peers' workers run in the peer environment
    (benchmarks/peers_env.sh: a virtual environment that sees this Python's packages, the
    package among them), so they import it as the driver does (the file alone no longer
    imports: timing.py imports the package's errors)."""
    from obscurances import timing as module

    return module


timing = _load_timing()


def _stats(ms: list[float]) -> dict:
    summary = timing.summary(ms)
    return {
        "median_ms": summary["median"],
        "min_ms": summary["min"],
        "max_ms": summary["max"],
        "fps": round(1000.0 / statistics.median(ms), 3),
        "frames": len(ms),
    }


# ================================================================================================
# Workers (run with --worker KIND in the peer venv). stdout is the protocol; everything the
# libraries print goes to stderr.
# ================================================================================================
class _VTKTool:
    def __init__(self, msg: dict):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        import numpy as np
        import pyvista as pv
        import vtk

        self.np = np
        theme_default = pv.global_theme.multi_samples
        if msg["msaa"] == "default":
            pass
        else:
            pv.global_theme.multi_samples = int(msg["msaa"])
            if int(msg["msaa"]) == 0:
                pv.global_theme.anti_aliasing = None
        data = np.load(msg["mesh"])
        mesh = pv.PolyData.from_regular_faces(data["positions"], data["faces"].astype(np.int64))
        w, h = msg["size"]
        self.pl = pv.Plotter(off_screen=True, window_size=[w, h])
        self.pl.add_mesh(mesh)
        self.pl.enable_ssao()  # PyVista's defaults: radius 0.5, bias 0.005, kernel 256, blur
        self.pl.show(auto_close=False)
        self.rw = self.pl.render_window
        cap = self.rw.ReportCapabilities()
        info = {}
        for line in cap.splitlines():
            if ":" in line:
                k, v = line.split(":", 1)
                info[k.strip()] = v.strip()
        import inspect

        sig = inspect.signature(pv.Plotter.enable_ssao)
        self.info = {
            "pyvista": pv.__version__,
            "vtk": vtk.vtkVersion.GetVTKVersion(),
            "render_window": self.rw.GetClassName(),
            "gl_renderer": info.get("OpenGL renderer string"),
            "gl_version": info.get("OpenGL version string"),
            "theme_multi_samples_default": theme_default,
            "theme_multi_samples": pv.global_theme.multi_samples,
            "theme_anti_aliasing": pv.global_theme.anti_aliasing,
            "render_window_multi_samples": self.rw.GetMultiSamples(),
            "enable_ssao_defaults": {
                k: p.default for k, p in sig.parameters.items() if k != "self"
            },
            "mesh_points": int(mesh.n_points),
            "mesh_triangles": int(mesh.n_cells),
            "frame": "render_window.Render() + render_window.WaitForCompletion()",
        }

    def camera(self, cam: dict) -> dict:
        c = self.pl.renderer.GetActiveCamera()
        c.SetPosition(*cam["eye"])
        c.SetFocalPoint(*cam["target"])
        c.SetViewUp(*cam["up"])
        c.SetViewAngle(cam["fov"])  # vertical, as obscurances' (UseHorizontalViewAngle off)
        c.SetClippingRange(cam["near"], cam["far"])
        return {"clipping_range": list(c.GetClippingRange())}

    def frame(self) -> None:
        vtk_frame(self.rw)

    def shot(self, path: str) -> None:
        self.frame()
        self.pl.screenshot(path)


def vtk_frame(render_window) -> None:
    """One timed PyVista frame: render and wait for the GL to finish (this worker's and
    peers.py's)."""
    render_window.Render()
    render_window.WaitForCompletion()


def panda_frame(base) -> None:
    """One timed Panda3D frame: render, and read the window back, which waits for the frame
    (its filters included) to finish (this worker's and peers.py's)."""
    base.graphicsEngine.renderFrame()
    base.win.getScreenshot()


def panda_window(size, title: str | None = None):
    """A Panda3D ShowBase with an onscreen window of ``size`` (pandagl: GLX on ``$DISPLAY``), no
    vsync, audio or multisampling, the mouse not driving the camera (this worker's and
    peers.py's)."""
    from panda3d.core import loadPrcFileData

    w, h = size
    loadPrcFileData(
        "",
        f"win-size {w} {h}\nload-display pandagl\nsync-video 0\naudio-library-name null\n"
        + (f"window-title {title}\n" if title else "")
        + "framebuffer-multisample 0\nnotify-level-glgsg warning\n",
    )
    from direct.showbase.ShowBase import ShowBase

    base = ShowBase(windowType="onscreen")
    base.disableMouse()
    return base


def panda_mesh(base, mesh: str) -> int:
    """:func:`write_mesh`'s file as one GeomNode under Panda3D's ``base.render`` (positions and
    normals interleaved, 32-bit indices), copied in through memoryviews (this worker and
    peers.py's); returns its triangle count."""
    import numpy as np
    from panda3d.core import Geom, GeomNode, GeomTriangles, GeomVertexData, GeomVertexFormat

    data = np.load(mesh)
    pos = data["positions"].astype(np.float32)
    nrm = data["normals"].astype(np.float32)
    faces = data["faces"].astype(np.uint32)
    vdata = GeomVertexData("mesh", GeomVertexFormat.getV3n3(), Geom.UHStatic)
    vdata.uncleanSetNumRows(len(pos))
    arr = vdata.modifyArray(0)
    memoryview(arr).cast("B")[:] = np.ascontiguousarray(np.hstack([pos, nrm])).tobytes()
    prim = GeomTriangles(Geom.UHStatic)
    prim.setIndexType(Geom.NTUint32)
    parr = prim.modifyVertices()
    parr.uncleanSetNumRows(faces.size)
    memoryview(parr).cast("B")[:] = faces.tobytes()
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    node = GeomNode("mesh")
    node.addGeom(geom)
    base.render.attachNewNode(node)
    return len(faces)


class _PandaTool:
    def __init__(self, msg: dict):
        import numpy as np

        self.np = np
        w, h = msg["size"]
        self.base = base = panda_window((w, h), "bench_peers")
        import panda3d
        from direct.filter.CommonFilters import CommonFilters
        from panda3d.core import AmbientLight, DirectionalLight

        triangles = panda_mesh(base, msg["mesh"])
        amb = AmbientLight("ambient")
        amb.setColor((0.4, 0.4, 0.4, 1))
        sun = DirectionalLight("sun")
        sun.setColor((0.6, 0.6, 0.6, 1))
        sun_np = base.render.attachNewNode(sun)
        sun_np.setHpr(30, -60, 0)
        base.render.setLight(base.render.attachNewNode(amb))
        base.render.setLight(sun_np)
        base.render.setShaderAuto()
        self.filters = CommonFilters(base.win, base.cam)
        self.aspect = w / h
        self.camera({**msg["camera"]})
        plain = self._image()
        ok = self.filters.setAmbientOcclusion()  # numsamples=16, its default
        ao = self._image()
        gsg = base.win.getGsg()
        self.info = {
            "panda3d": panda3d.__version__,
            "display": base.pipe.getType().getName(),
            "gl_renderer": gsg.getDriverRenderer(),
            "gl_version": gsg.getDriverVersion(),
            "gl_vendor": gsg.getDriverVendor(),
            "set_ambient_occlusion_returned": bool(ok),
            "ao_samples": 16,
            "ao_mean_abs_change_8bit": float(np.abs(ao.astype(float) - plain.astype(float)).mean()),
            "mesh_triangles": triangles,
            "frame": "base.graphicsEngine.renderFrame() + base.win.getScreenshot()",
        }
        if not ok or self.info["ao_mean_abs_change_8bit"] == 0.0:
            raise RuntimeError(
                "CommonFilters.setAmbientOcclusion() did not change the image "
                f"(returned {ok}): the AO filter is not drawn on {self.info['gl_renderer']}"
            )

    def _image(self):
        self.base.graphicsEngine.renderFrame()
        self.base.graphicsEngine.renderFrame()
        tex = self.base.win.getScreenshot()
        return self.np.frombuffer(bytes(tex.getRamImageAs("RGB")), self.np.uint8)

    def camera(self, cam: dict) -> dict:
        from panda3d.core import Point3, Vec3

        self.base.camera.setPos(*cam["eye"])
        self.base.camera.lookAt(Point3(*cam["target"]), Vec3(*cam["up"]))
        vfov = cam["fov"]
        hfov = math.degrees(2 * math.atan(math.tan(math.radians(vfov) / 2) * self.aspect))
        lens = self.base.camLens
        lens.setFov(hfov, vfov)
        lens.setNearFar(cam["near"], cam["far"])
        return {"fov": list(lens.getFov())}

    def frame(self) -> None:
        panda_frame(self.base)

    def shot(self, path: str) -> None:
        from panda3d.core import Filename

        self.base.graphicsEngine.renderFrame()
        self.base.graphicsEngine.renderFrame()
        self.base.win.saveScreenshot(Filename.fromOsSpecific(path))


def _serve(tool_cls) -> None:
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    tool = None
    for line in sys.stdin:
        msg = json.loads(line)
        try:
            cmd = msg["cmd"]
            if cmd == "setup":
                tool = tool_cls(msg)
                reply = {"info": tool.info}
            elif cmd == "camera":
                reply = tool.camera(msg["camera"])
            elif cmd == "warmup":
                reply = {"frames": timing.warm_up(tool.frame, msg["seconds"])}
            elif cmd == "frames":
                reply = {"ms": timing.frame_times(tool.frame, msg["k"])}
            elif cmd == "shot":
                tool.shot(msg["path"])
                reply = {}
            elif cmd == "quit":
                proto.write("{}\n")
                break
            else:
                reply = {"error": f"unknown command {cmd}"}
        except Exception as exc:  # reported to the driver, which records it
            reply = {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}
        proto.write(json.dumps(reply) + "\n")
    proto.flush()


# ================================================================================================
# Driver side
# ================================================================================================
class ToolError(RuntimeError):
    pass


class Worker:
    """A peer tool in its own process, driven over stdin/stdout with JSON lines."""

    def __init__(self, name: str, argv: list[str], env: dict, log: Path):
        self.name, self.log = name, log
        self.stderr = open(log, "w")
        self.proc = subprocess.Popen(
            argv,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.stderr,
            env=env,
            text=True,
            bufsize=1,
        )

    def _tail(self) -> str:
        self.stderr.flush()
        try:
            lines = self.log.read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return " | ".join(lines[-6:])

    def request(self, msg: dict, timeout: float = WORKER_TIMEOUT_S) -> dict:
        try:
            self.proc.stdin.write(json.dumps(msg) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            raise ToolError(f"worker exited (rc {self.proc.poll()}): {self._tail()}") from None
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            raise ToolError(f"no answer to {msg['cmd']} within {timeout:.0f} s: {self._tail()}")
        line = self.proc.stdout.readline()
        if not line:
            self.proc.wait(5)
            raise ToolError(f"worker exited (rc {self.proc.returncode}): {self._tail()}")
        reply = json.loads(line)
        if "error" in reply:
            raise ToolError(reply["error"])
        return reply

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.request({"cmd": "quit"}, timeout=30)
            except (ToolError, OSError, ValueError):
                pass
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.stderr.close()


class ObscurancesTool:
    """Tool A, in this process."""

    def __init__(self, scene, size):
        import moderngl

        import obscurances
        from obscurances import Renderer, SSOSettings
        from obscurances.settings import BANDS

        self.size = size
        self.settings = SSOSettings().validate()
        self.renderer = Renderer()
        self.renderer.set_scene(scene)
        self.cam = None
        s = self.settings
        self.info = {
            "obscurances": obscurances.__version__,
            "moderngl": moderngl.__version__,
            "gl_renderer": self.renderer.ctx.info["GL_RENDERER"],
            "gl_version": self.renderer.ctx.info["GL_VERSION"],
            "bands_enabled": {b: s.band(b).enabled for b in BANDS},
            "band_resolution_divisor": {b: s.band(b).resolution for b in BANDS},
            "band_samples": {b: s.band(b).samples for b in BANDS},
            "bleeding": s.bleeding,
            "settings": json.loads(s.resolved(scene.diagonal).to_json()),
            "frame": "Renderer.render(camera, SSOSettings(), size, timing=False, "
            "keep_bands=False) + ctx.finish()",
        }

    def request(self, msg: dict, timeout: float | None = None) -> dict:
        cmd = msg["cmd"]
        if cmd == "camera":
            from obscurances import Camera

            c = msg["camera"]
            self.cam = Camera(c["eye"], c["target"], c["up"], c["fov"], c["near"], c["far"])
            return {}
        if cmd == "warmup":
            return {"frames": timing.warm_up(self.frame, msg["seconds"])}
        if cmd == "frames":
            return {"ms": timing.frame_times(self.frame, msg["k"])}
        if cmd == "shot":
            self.shot(msg["path"])
            return {}
        raise ToolError(f"unknown command {cmd}")

    def frame(self) -> None:
        self.renderer.render(self.cam, self.settings, self.size, timing=False, keep_bands=False)
        self.renderer.ctx.finish()

    def shot(self, path: str) -> None:
        import numpy as np
        from PIL import Image

        from obscurances.color import linear_to_srgb
        from obscurances.passes import read_texture

        self.frame()
        img = read_texture(self.renderer.combiner.final, 3)
        Image.fromarray((np.clip(linear_to_srgb(img), 0, 1) * 255 + 0.5).astype(np.uint8)).save(
            path
        )

    def close(self) -> None:
        self.renderer.release()


_XVFB_PIPES: list[int] = []


def start_xvfb() -> tuple[subprocess.Popen | None, str | None, str | None]:
    """Start ``Xvfb -displayfd``; returns (process, DISPLAY, why it could not start)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        return None, None, "Xvfb is not installed (apt-get install -y xvfb xauth)"
    r, w = os.pipe()
    proc = subprocess.Popen(
        [exe, "-displayfd", str(w), "-screen", "0", "1920x1200x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    # Read up to the newline and keep the pipe open while Xvfb runs: closing it early makes a
    # late write of Xvfb's end SIGPIPE and kill the server.
    buf, deadline = b"", time.monotonic() + 30
    while not buf.endswith(b"\n") and time.monotonic() < deadline:
        ready, _, _ = select.select([r], [], [], max(0.0, deadline - time.monotonic()))
        chunk = os.read(r, 64) if ready else b""
        if not chunk:
            break
        buf += chunk
    num = buf.decode().strip()
    _XVFB_PIPES.append(r)
    if not num or proc.poll() is not None:
        proc.kill()
        proc.wait()
        return None, None, f"Xvfb did not report a display within 30 s (rc {proc.returncode})"
    return proc, f":{num}", None


def camera_dict(cam) -> dict:
    return {
        "eye": list(cam.eye),
        "target": list(cam.target),
        "up": list(cam.up),
        "fov": cam.fov,
        "near": cam.near,
        "far": cam.far,
    }


def write_mesh(scene, path: Path) -> dict:
    import numpy as np

    pos, faces, nrm, base = [], [], [], 0
    for part in scene.parts:
        pos.append(part.positions)
        nrm.append(part.smooth_normals())
        faces.append(part.faces.astype(np.int64) + base)
        base += len(part.positions)
    positions = np.concatenate(pos).astype(np.float32)
    np.savez(
        path,
        positions=positions,
        faces=np.concatenate(faces).astype(np.uint32),
        normals=np.concatenate(nrm).astype(np.float32),
    )
    return {"vertices": len(positions), "triangles": sum(len(f) for f in faces)}


def _record(args: argparse.Namespace) -> dict:
    """The result's head: what, how, where; filled in by :func:`run`."""
    return {
        "what": "per-frame wall-clock ms, same mesh, camera and size, interleaved round-robin",
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": machine(),
        "model": shown(args.model),
        "size": list(args.size),
        "rounds": args.rounds,
        "frames_per_round": args.frames,
        "warmup_s": args.warmup,
        "target_ratio": TARGET_RATIO,
        "tools": {},
        "not_run": [],
        "cases": {},
    }


def _cameras(result: dict, scene, args: argparse.Namespace) -> None:
    """The two cameras (the flags' interior one, the CLI's framing) into the result."""
    from obscurances import Camera
    from obscurances.api import frame_camera

    interior = Camera(args.eye, args.target, (0.0, 1.0, 0.0), args.fov).with_clip_planes(
        scene.bounds
    )
    cameras = {"interior": interior, "auto": frame_camera(scene, args.size)}
    cameras["auto"] = cameras["auto"].with_clip_planes(scene.bounds)
    result["cameras"] = {k: camera_dict(c) for k, c in cameras.items()}
    result["camera_notes"] = {
        "interior": f"--eye {','.join(f'{v:g}' for v in args.eye)} --target "
        f"{','.join(f'{v:g}' for v in args.target)} --fov {args.fov:g}",
        "auto": "obscurances.api.frame_camera(scene, size) (the CLI's default camera)",
    }


def _start_peers(result: dict, tools: dict, args: argparse.Namespace, tmp: Path):
    """The peers' workers set up into ``tools`` (those that cannot run into ``not_run``);
    returns the Xvfb process Panda3D needs, or None."""
    xvfb = None
    peers = [
        ("pyvista_ssao_default_msaa", "vtk", {"msaa": "default"}, {}),
        ("pyvista_ssao_msaa_off", "vtk", {"msaa": 0}, {}),
    ]
    if not args.no_panda:
        xvfb, display, why = start_xvfb()
        if xvfb is None:
            result["not_run"].append({"tool": "panda3d_ao", "why": why})
        else:
            result["xvfb_display"] = display
            peers.append(("panda3d_ao", "panda", {}, {"DISPLAY": display}))
    else:
        result["not_run"].append({"tool": "panda3d_ao", "why": "--no-panda"})
    for name, kind, extra, env_extra in peers:
        env = {k: v for k, v in os.environ.items() if k != "DISPLAY" or kind == "panda"}
        env.update(env_extra)
        env["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
        w = Worker(
            name,
            [str(args.peer_python), str(Path(__file__).resolve()), "--worker", kind],
            env,
            tmp / f"{name}.log",
        )
        setup = {"cmd": "setup", "mesh": str(tmp / "mesh.npz"), "size": list(args.size)}
        try:
            reply = w.request({**setup, "camera": result["cameras"]["interior"], **extra})
            tools[name] = w
            result["tools"][name] = reply["info"]
            print(
                f"bench_peers: {name} ready: {reply['info'].get('gl_renderer')}",
                file=sys.stderr,
            )
        except (ToolError, OSError) as exc:
            result["not_run"].append({"tool": name, "why": str(exc)})
            print(f"bench_peers: {name} cannot run: {exc}", file=sys.stderr)
            w.close()
    return xvfb


def _measure(result: dict, tools: dict, args: argparse.Namespace) -> None:
    """Warm-up (every tool on every camera), then interleaved rounds: A B C ... per camera,
    per round; a tool that fails leaves the rounds (and ``tools``) with its reason."""
    for case, cam in result["cameras"].items():
        for name, tool in tools.items():
            tool.request({"cmd": "camera", "camera": cam})
            n = tool.request({"cmd": "warmup", "seconds": args.warmup})["frames"]
            result["cases"].setdefault(case, {}).setdefault(name, {})["warmup_frames"] = n
    for r in range(args.rounds):
        for case, cam in result["cameras"].items():
            for name, tool in list(tools.items()):
                entry = result["cases"][case][name]
                try:
                    tool.request({"cmd": "camera", "camera": cam})
                    ms = tool.request({"cmd": "frames", "k": args.frames})["ms"]
                except ToolError as exc:
                    result["not_run"].append({"tool": name, "why": f"failed in round {r}: {exc}"})
                    tools.pop(name).close()
                    continue
                entry.setdefault("ms_by_round", []).append([round(m, 3) for m in ms])
        summary = ", ".join(
            f"{n} {statistics.median(result['cases']['interior'][n]['ms_by_round'][-1]):.0f}"
            for n in tools
            if result["cases"]["interior"].get(n, {}).get("ms_by_round")
        )
        print(f"bench_peers: round {r + 1}/{args.rounds} interior ms: {summary}", file=sys.stderr)
    if args.shots:
        args.shots.mkdir(parents=True, exist_ok=True)
        for case, cam in result["cameras"].items():
            for name, tool in tools.items():
                tool.request({"cmd": "camera", "camera": cam})
                tool.request({"cmd": "shot", "path": str(args.shots / f"{name}_{case}.png")})


def _ratios(result: dict) -> None:
    """Statistics and pair-by-pair ratios against A of the same round and camera."""
    for per_tool in result["cases"].values():
        a_rounds = per_tool.get("obscurances", {}).get("ms_by_round", [])
        for name, entry in per_tool.items():
            frames = [m for rnd in entry.get("ms_by_round", []) for m in rnd]
            if not frames:
                continue
            entry.update(_stats(frames))
            if name == "obscurances" or not a_rounds:
                continue
            ratios, round_ratios = [], []
            for a, b in zip(a_rounds, entry["ms_by_round"], strict=False):
                a_med = statistics.median(a)
                ratios += [round(m / a_med, 3) for m in b]
                round_ratios.append(round(statistics.median(b) / a_med, 3))
            entry["ratio_to_obscurances_per_frame"] = ratios
            entry["ratio_to_obscurances_per_round"] = round_ratios
            entry["ratio_median"] = round(statistics.median(ratios), 3)
            entry["ratio_min"] = round(min(ratios), 3)
            entry["ratio_max"] = round(max(ratios), 3)


def run(args: argparse.Namespace) -> dict:
    """Our renderer and the peers' workers on one mesh, cameras and size, interleaved."""
    import numpy as np  # noqa: F401  (the driver needs NumPy through obscurances anyway)

    from obscurances.loaders import load_scene

    t0 = time.perf_counter()
    result = _record(args)
    result["git"] = git_state()
    scene = load_scene(str(args.model))
    result["triangles"] = scene.triangle_count
    result["scene_diagonal"] = scene.diagonal
    _cameras(result, scene, args)
    tmp = Path(tempfile.mkdtemp(prefix="bench_peers_"))
    result["mesh"] = write_mesh(scene, tmp / "mesh.npz")
    tools: dict = {}
    xvfb = None
    try:
        tools["obscurances"] = ObscurancesTool(scene, args.size)
        result["tools"]["obscurances"] = tools["obscurances"].info
        xvfb = _start_peers(result, tools, args, tmp)
        _measure(result, tools, args)
    finally:
        for tool in tools.values():
            tool.close()
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait(10)
            for fd in _XVFB_PIPES:
                os.close(fd)
        shutil.rmtree(tmp, ignore_errors=True)
    _ratios(result)
    result["machine"]["loadavg_end"] = loadavg()
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    return result


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    p.add_argument("--size", type=parse_size, default=(800, 600), help="WxH; default 800x600")
    p.add_argument("--rounds", type=int, default=6, help="interleaved rounds; default 6")
    p.add_argument("--frames", type=int, default=3, help="frames per tool per round; default 3")
    p.add_argument("--warmup", type=float, default=1.0, help="seconds per tool and camera")
    p.add_argument("--eye", type=parse_vec3, default=tuple(map(float, INTERIOR.eye)))
    p.add_argument("--target", type=parse_vec3, default=tuple(map(float, INTERIOR.target)))
    p.add_argument("--fov", type=float, default=float(INTERIOR.fov))
    p.add_argument("--json", type=Path, default=ROOT / "docs" / "bench" / "peers.json")
    p.add_argument(
        "--peer-python",
        type=Path,
        default=DEFAULT_PEER_PYTHON if DEFAULT_PEER_PYTHON.exists() else Path(sys.executable),
        help="Python with pyvista, vtk and panda3d; default ../peervenv/bin/python",
    )
    p.add_argument("--no-panda", action="store_true", help="skip Panda3D")
    p.add_argument("--shots", type=Path, default=None, help="save one frame per tool and camera")
    p.add_argument("--write-doc", action="store_true", help="regenerate docs/performance.md")
    p.add_argument("--worker", choices=("vtk", "panda"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.rounds < 1 or args.frames < 1:
        p.error("--rounds and --frames must be at least 1")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.worker:
        _serve(_VTKTool if args.worker == "vtk" else _PandaTool)
        return 0
    result = run(args)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    for case, per_tool in result["cases"].items():
        for name, e in per_tool.items():
            if "median_ms" in e:
                ratio = f", ratio x{e['ratio_median']:.1f}" if "ratio_median" in e else ""
                print(
                    f"{case:8s} {name:26s} {e['median_ms']:8.1f} ms "
                    f"[{e['min_ms']:.0f}-{e['max_ms']:.0f}] {e['fps']:6.2f} fps{ratio}"
                )
    for nr in result["not_run"]:
        print(f"not run: {nr['tool']}: {nr['why']}")
    print(f"bench_peers: wrote {args.json} in {result['wall_s']} s")
    if args.write_doc:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import cost_model

        cost_model.write_doc(peers_path=args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
