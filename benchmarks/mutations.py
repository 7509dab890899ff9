"""Mutation check: deliberate bugs, one at a time, each in a copy of HEAD; the suite catches each.

    python benchmarks/mutations.py                      # every mutation; JSON to docs/bench/
    python benchmarks/mutations.py --only exp-unnormalised --only low-png-from-mid
    python benchmarks/mutations.py --list               # names and what each breaks
    python benchmarks/mutations.py --check              # does every mutation still apply?

For each mutation: ``git archive`` of the commit that was HEAD when the run began (others may
commit meanwhile) into a fresh temporary folder, the mutation's edits applied there (each an
exact text that must occur once: a mutation whose text moved fails with "mutation no longer
applies" instead of mutating nothing), then pytest in that folder with
``PYTHONPATH`` at the copy's ``src`` (checked: the copy's ``obscurances`` is the one imported,
by the suite's subprocesses too), ``-x -q -p no:cacheprovider``. A mutation is *caught* when a
test fails (pytest's exit 1, or 2 for an error while collecting), *survived* when the suite
passes. The tests that a mutation names run first, the rest of the suite only if they pass
(the verdict is the suite's either way; it saves the two shared cores the whole suite for each).

``tests/test_golden.py`` is left out unless ``--with-goldens``: the goldens run on llvmpipe
alone (they skip on every other renderer), so a bug they alone catch goes unseen on a GPU.

Writes a JSON report (``--json``, default ``docs/bench/mutations.json``) and exits 1 when any
mutation survived or no longer applies (issue 14, item 12).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from toolkit import BENCH, ROOT, git_state, provenance, write_json

Edit = tuple[str, str, str]  # file (repository path), exact old text (once), new text


@dataclass(frozen=True)
class Mutation:
    name: str
    why: str  # what the bug breaks, as a user would see it
    test: str  # the test file expected to catch it (run first)
    edits: tuple[Edit, ...]

    def __init__(self, name: str, why: str, test: str, *edits: Edit):  # as many edits as it takes
        for k, v in (("name", name), ("why", why), ("test", test), ("edits", edits)):
            object.__setattr__(self, k, v)


SC = "src/obscurances/settings/constants.py"
SP = "src/obscurances/settings/patterns.py"
SO = "src/obscurances/settings/options.py"
R_COMBINE = "src/obscurances/twins/combine.py"
R_COMPOSITE = "src/obscurances/twins/composite.py"
R_HORIZON = "src/obscurances/twins/horizon.py"
R_OBSCURANCE = "src/obscurances/twins/obscurance.py"
R_OCCLUDER = "src/obscurances/twins/occluder.py"
R_TRANSFER = "src/obscurances/twins/transfer.py"
PICTURES = "src/obscurances/maps.py"  # the PNGs that output.write_files writes
SH = "src/obscurances/shaders/"
EFFECTS = "tests/test_effects.py"
TRANSFER = "tests/test_transfer_quadrature.py"
CONSTANTS = "tests/test_constants_independent.py"
OUTPUTS = "tests/test_output_files.py"

MUTATIONS: tuple[Mutation, ...] = (
    # --- the composite's constants (settings.composite_constants): --direct, --ambient, ...
    Mutation(
        "composite-ignores-direct",
        "--direct has no effect (the default intensity always)",
        EFFECTS,
        (SC, "np.array([settings.direct] * 3", "np.array([SSOSettings.direct] * 3"),
    ),
    Mutation(
        "composite-ignores-ambient",
        "--ambient has no effect",
        EFFECTS,
        (SC, "np.float32) * settings.ambient", "np.float32) * SSOSettings.ambient"),
    ),
    Mutation(
        "composite-ignores-ambient-color",
        "--ambient-color has no effect (white ambient light)",
        EFFECTS,
        (SC, "np.asarray(settings.ambient_color, np.float32)", "np.ones(3, np.float32)"),
    ),
    Mutation(
        "composite-ignores-light-dir",
        "--light-dir has no effect",
        EFFECTS,
        (SC, "np.asarray(settings.light_dir, np.float64)", "np.asarray(SSOSettings.light_dir)"),
    ),
    Mutation(
        "light-dir-not-normalised",
        "a --light-dir that is not unit scales the direct light by its length",
        EFFECTS,
        (SC, "d = d / np.linalg.norm(d)", "d = d / 1.0"),
    ),
    Mutation(
        "composite-ignores-background",
        "--background has no effect",
        EFFECTS,
        (SC, "[*settings.background, 1.0]", "[*SSOSettings.background, 1.0]"),
    ),
    Mutation(
        "direct-light-two-sided",
        "faces turned away from the light are lit (abs instead of max(n.l, 0), shader and twin)",
        EFFECTS,
        (SH + "composite.glsl", "max(dot(n, light_dir.xyz), 0.0)", "abs(dot(n, light_dir.xyz))"),
        (R_COMPOSITE, "ndl = np.maximum(", "ndl = np.abs("),
        (R_COMPOSITE, ".sum(-1, keepdims=True), 0)", ".sum(-1, keepdims=True))"),
    ),
    # --- the files written (output.images)
    Mutation(
        "low-png-from-mid",
        "low.png shows the mid band",
        OUTPUTS,
        (PICTURES, '"low": map8(maps.low,', '"low": map8(maps.mid,'),
    ),
    Mutation(
        "mid-png-from-low",
        "mid.png shows the low band",
        OUTPUTS,
        (PICTURES, '"mid": map8(maps.mid,', '"mid": map8(maps.low,'),
    ),
    Mutation(
        "high-png-from-mid",
        "high.png shows the mid band",
        OUTPUTS,
        (PICTURES, '"high": map8(maps.high,', '"high": map8(maps.mid,'),
    ),
    Mutation(
        "final-png-not-srgb",
        "final.png holds linear values (too dark on screen)",
        OUTPUTS,
        (PICTURES, '"final": to_srgb8(maps.final)', '"final": factor8(maps.final)'),
    ),
    Mutation(
        "bleeding-png-grey",
        "bleeding.png shows the scalar map, without colour",
        OUTPUTS,
        (PICTURES, '"bleeding": map8(maps.obscurance_rgb,', '"bleeding": map8(maps.obscurance,'),
    ),
    # --- transfer functions, in the shader and its NumPy twin alike
    Mutation(
        "exp-unnormalised",
        "the exp transfer's normalisation dropped (shader and twin): rho(d_max) = 0.63, not 1",
        TRANSFER,
        (
            SH + "transfer.glsl",
            "return (1.0 - exp(-x)) / (1.0 - exp(-1.0));",
            "return 1.0 - exp(-x);",
        ),
        (
            R_TRANSFER,
            "return ((1.0 - np.exp(-x)) / (1.0 - np.exp(F32(-1.0)))).astype(F32)",
            "return (1.0 - np.exp(-x)).astype(F32)",
        ),
    ),
    Mutation(
        "sqrt-as-linear",
        "the paper's sqrt transfer computes the linear one (shader and twin)",
        TRANSFER,
        (SH + "transfer.glsl", "return sqrt(x);", "return x;"),
        (
            R_TRANSFER,
            "if kind == Transfer.SQRT:\n        return np.sqrt(x)",
            "if kind == Transfer.SQRT:\n        return x",
        ),
    ),
    Mutation(
        "linear-as-sqrt",
        "the linear transfer computes sqrt (shader and twin)",
        TRANSFER,
        (
            SH + "transfer.glsl",
            "SSO_TRANSFER_LINEAR\n    return x;",
            "SSO_TRANSFER_LINEAR\n    return sqrt(x);",
        ),
        (
            R_TRANSFER,
            "if kind == Transfer.LINEAR:\n        return x",
            "if kind == Transfer.LINEAR:\n        return np.sqrt(x)",
        ),
    ),
    # --- the paper's estimator
    Mutation(
        "limit-angle-ignored",
        "--BAND-angle has no effect: every sample above the tangent plane counts (settings)",
        TRANSFER,
        (SC, "cos_limit=math.cos(math.radians(b.angle)),", "cos_limit=0.0,"),
    ),
    Mutation(
        "limit-angle-dropped",
        "the limit-angle test dropped from the acceptance (shader and twin)",
        TRANSFER,
        (SH + "obscurance.frag", "h > d * cos_limit && h > bias", "h > bias"),
        (R_OBSCURANCE, "(hgt > d * F32(c.cos_limit)) & (hgt > F32(c.bias))", "(hgt > F32(c.bias))"),
    ),
    Mutation(
        "paper-divides-by-all-samples",
        "the paper's estimator divides by every sample, not the accepted ones (shader and twin)",
        TRANSFER,
        (SH + "obscurance.frag", "? sum / accepted :", "? sum / float(SSO_SAMPLES) :"),
        (R_OBSCURANCE, "total / np.maximum(accepted, 1)[:, None]", "total / F32(c.samples)"),
    ),
    Mutation(
        "hemisphere-open-dropped",
        "the hemisphere estimator counts open samples as 0 (shader and twin)",
        TRANSFER,
        (
            SH + "obscurance.frag",
            "(sum + vec4(float(SSO_SAMPLES) - accepted)) / float(SSO_SAMPLES)",
            "sum / float(SSO_SAMPLES)",
        ),
        (
            R_OBSCURANCE,
            "(total + (c.samples - accepted)[:, None]) / F32(c.samples)",
            "total / F32(c.samples)",
        ),
    ),
    Mutation(
        "bleeding-inverted",
        "--bleeding 1 gives grey and 0 the occluder's colour (shader and twin)",
        EFFECTS,
        (SH + "occluder.glsl", "mix(vec3(1.0), c, bleeding)", "mix(c, vec3(1.0), bleeding)"),
        (
            R_OCCLUDER,
            "(F32(1.0 - bleeding) + col * F32(bleeding))",
            "(F32(bleeding) + col * F32(1.0 - bleeding))",
        ),
    ),
    # --- the horizon estimator (horizon.frag and reference.horizon)
    Mutation(
        "horizon-beyond-reach-closed",
        "the horizon estimator closes the sectors of hits beyond d_max (shader and twin)",
        TRANSFER,
        (SH + "horizon.frag", "* vec4(c, 1.0) : vec4(1.0);", "* vec4(c, 1.0) : vec4(0.0);"),
        (R_HORIZON, "np.c_[col, np.ones_like(rho)], 1", "np.c_[col, np.ones_like(rho)], 0"),
    ),
    Mutation(
        "horizon-ignores-hit-distance",
        "the horizon estimator weighs every hit as touching P: rho(0) (shader and twin)",
        TRANSFER,
        (SH + "horizon.frag", "sso_transfer(dist / d_max)", "sso_transfer(0.0)"),
        (
            R_HORIZON,
            "rho = transfer(np.where(dist < d_max, dist / d_max, 0), c.transfer)",
            "rho = transfer(np.zeros_like(dist), c.transfer)",
        ),
    ),
    # --- the band constants (the twin reads the same objects: only an independent test sees)
    Mutation(
        "bias-not-scaled",
        "--bias is used in world units instead of a fraction of d_max",
        CONSTANTS,
        (SC, "bias=float(settings.bias) * d_max,", "bias=float(settings.bias),"),
    ),
    Mutation(
        "normalize-bleeding-ignored",
        "--normalize-bleeding has no effect (the occluder's raw colour always)",
        CONSTANTS,
        (SC, "if settings.normalize_bleeding and mean_albedo is not None:", "if False:"),
    ),
    Mutation(
        "dmax-abs-ignored",
        "--BAND-dmax-abs has no effect",
        CONSTANTS,
        (
            SO,
            "float(self.dmax_abs) if self.dmax_abs is not None else float(self.dmax)",
            "float(self.dmax)",
        ),
    ),
    Mutation(
        "focal-from-width",
        "the pixels per world unit taken from the projection's x scale (wrong off aspect 1)",
        CONSTANTS,
        (
            "src/obscurances/camera.py",
            "float(projection[1, 1]) * height",
            "float(projection[0, 0]) * height",
        ),
    ),
    Mutation(
        "band-focal-not-scaled",
        "a band below full size projects d_max with the full-size focal length",
        CONSTANTS,
        (
            "src/obscurances/renderer.py",
            "settings, b, diagonal, focal / k,",
            "settings, b, diagonal, focal,",
        ),
    ),
    Mutation(
        "max-radius-from-width",
        "--BAND-max-radius taken as a fraction of the image width, not its height",
        CONSTANTS,
        (
            "src/obscurances/renderer.py",
            "focal / k, src.size[1], mean_albedo",
            "focal / k, src.size[0], mean_albedo",
        ),
    ),
    # --- the combination
    Mutation(
        "min-combines-as-product",
        "--combine min multiplies the bands (shader and twin)",
        EFFECTS,
        (SH + "combine.frag", "o = min(o, b[i]);", "o *= b[i];"),
        (R_COMBINE, "out = np.minimum(out, b)", "out = out * b"),
    ),
    Mutation(
        "mean-ignores-weights",
        "--BAND-weight has no effect on --combine mean",
        EFFECTS,
        (
            SC,
            "w = [settings.band(b).weight if settings.band(b).enabled else 0.0 for b in BANDS]",
            "w = [1.0 if settings.band(b).enabled else 0.0 for b in BANDS]",
        ),
    ),
    Mutation(
        "tile-ignores-seed",
        "--seed has no effect on the tile pattern",
        CONSTANTS,
        (
            SP,
            "default_rng([int(seed) & 0xFFFFFFFF, BANDS.index(band), 2])",
            "default_rng([0, BANDS.index(band), 2])",
        ),
    ),
    Mutation(
        "temporal-frames-ignored",
        "--temporal-frames has no effect (a history of 16 frames always)",
        CONSTANTS,
        (SC, "frames=int(settings.temporal_frames),", "frames=16,"),
    ),
)


class MutationError(Exception):
    pass


def _copy_head(folder: Path, commit: str) -> None:
    archive = subprocess.run(["git", "archive", commit], cwd=ROOT, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)


def apply(mutation: Mutation, folder: Path) -> None:
    """Apply every edit to the copy in ``folder``; raise MutationError where one does not fit."""
    for path, old, new in mutation.edits:
        file = folder / path
        text = file.read_text(encoding="utf-8") if file.exists() else ""
        count = text.count(old)
        if count != 1:
            where = "not found" if count == 0 else f"found {count} times"
            raise MutationError(f"mutation no longer applies: {path}: {old!r} {where}")
        file.write_text(text.replace(old, new), encoding="utf-8")


def _env(folder: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "OBSCURANCES_SHADER_DIR"}
    env["PYTHONPATH"] = str(folder / "src")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def _check_import(folder: Path, env: dict[str, str]) -> None:
    """The copy's package is the one imported (the editable install points at the checkout)."""
    code = "import obscurances; print(obscurances.__file__)"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=folder, env=env, capture_output=True, text=True
    )
    first = out.stdout.splitlines()[0] if out.stdout else out.stderr.strip()[-300:]
    if not Path(first).resolve().is_relative_to(folder.resolve()):
        raise MutationError(f"the copy is not what is imported: obscurances from {first}")


def _pytest(folder: Path, env: dict[str, str], args: list[str], timeout: float) -> tuple[int, str]:
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *args]
    try:
        run = subprocess.run(
            cmd, cwd=folder, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return -1, f"timed out after {timeout:.0f} s"
    return run.returncode, run.stdout + run.stderr


def _assertion(output: str) -> str:
    """The first few ``E`` lines of pytest's report: what the catching test saw."""
    lines = [x[1:].strip() for x in output.splitlines() if x.startswith("E ")]
    return " | ".join(x for x in lines if x)[:400]


def _first_failure(output: str) -> str:
    m = re.search(r"^(?:FAILED|ERROR) (\S+)", output, re.M)
    return m.group(1) if m else output.strip().splitlines()[-1][:200] if output.strip() else ""


@contextlib.contextmanager
def _copy(commit: str, mutation: Mutation | None = None):
    """A fresh copy of ``commit`` (``mutation`` applied) and the environment that imports it,
    removed afterwards; raises MutationError where the mutation does not fit or the copy is
    not what gets imported."""
    name = mutation.name if mutation else "baseline"
    folder = Path(tempfile.mkdtemp(prefix=f"mutation-{name}-"))
    try:
        _copy_head(folder, commit)
        if mutation is not None:
            apply(mutation, folder)
        env = _env(folder)
        _check_import(folder, env)
        yield folder, env
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def run_baseline(chosen: list[Mutation], commit: str, timeout: float) -> dict:
    """HEAD unmutated must pass the tests the mutations name (else no verdict means anything)."""
    t0 = time.monotonic()
    try:
        with _copy(commit) as (folder, env):
            named = sorted({m.test for m in chosen if (folder / m.test).exists()})
            code, output = _pytest(folder, env, named, timeout) if named else (0, "")
        verdict = "passed" if code == 0 else "failed"
        detail = "" if code == 0 else _first_failure(output)
    except MutationError as exc:
        verdict, detail, named = "failed", str(exc), []
    seconds = round(time.monotonic() - t0, 1)
    return {"verdict": verdict, "detail": detail, "tests": named, "seconds": seconds}


def _verdict(folder: Path, env: dict, mutation: Mutation, goldens: bool, timeout: float) -> dict:
    """The suite on a mutated copy: the tests the mutation names first, then the rest."""
    ignore = [] if goldens else ["--ignore=tests/test_golden.py"]
    first = [mutation.test] if (folder / mutation.test).exists() else []
    rounds = [first] if first else []
    rounds.append([*ignore, *(f"--ignore={t}" for t in first), "tests"])
    for args in rounds:
        code, output = _pytest(folder, env, args, timeout)
        output = output.replace(f"{folder}/", "")  # paths relative to the copy, as in the repo
        if code in (1, 2):
            return {
                "verdict": "caught",
                "caught_by": _first_failure(output),
                "saw": _assertion(output),
            }
        if code != 0:
            return {
                "verdict": "error",
                "caught_by": f"pytest exit {code}: {_first_failure(output)}",
            }
    return {"verdict": "survived", "caught_by": ""}


def run_one(mutation: Mutation, commit: str, goldens: bool, timeout: float) -> dict:
    t0 = time.monotonic()
    files = sorted({e[0] for e in mutation.edits})
    result = {"name": mutation.name, "why": mutation.why, "files": files}
    try:
        with _copy(commit, mutation) as (folder, env):
            result.update(_verdict(folder, env, mutation, goldens, timeout))
    except MutationError as exc:
        result.update(verdict="no longer applies", caught_by=str(exc))
    result["seconds"] = round(time.monotonic() - t0, 1)
    return result


def _check_all(chosen: list[Mutation], commit: str) -> int:
    """Apply each mutation to its own fresh copy of HEAD, run nothing."""
    bad = 0
    with tempfile.TemporaryDirectory(prefix="mutations-check-") as tmp:
        pristine = Path(tmp) / "head"
        pristine.mkdir()
        _copy_head(pristine, commit)
        for m in chosen:
            folder = Path(tmp) / m.name
            shutil.copytree(pristine, folder)
            try:
                apply(m, folder)
                print(f"applies            {m.name}")
            except MutationError as exc:
                bad += 1
                print(f"no longer applies  {m.name}: {exc}")
            shutil.rmtree(folder)
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--only", action="append", default=[], metavar="NAME", help="run this mutation (repeatable)"
    )
    p.add_argument("--list", action="store_true", help="list the mutations and exit")
    p.add_argument(
        "--check", action="store_true", help="only check that every mutation applies to HEAD"
    )
    p.add_argument("--with-goldens", action="store_true", help="let tests/test_golden.py catch too")
    p.add_argument("--timeout", type=float, default=1200.0, help="seconds for one pytest run")
    p.add_argument("--json", type=Path, default=BENCH / "mutations.json")
    args = p.parse_args(argv)
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:32s} {m.why}")
        return 0
    names = {m.name for m in MUTATIONS}
    unknown = sorted(set(args.only) - names)
    if unknown:
        print(f"mutations: unknown {', '.join(unknown)}: --list shows the names", file=sys.stderr)
        return 2
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    commit = git_state()["head"]  # every copy is made from it, though others commit meanwhile
    if args.check:
        return _check_all(chosen, commit)
    started = time.monotonic()
    baseline = run_baseline(chosen, commit, args.timeout)
    print(f"baseline           {baseline['seconds']:7.1f} s  {baseline['verdict']}", flush=True)
    if baseline["verdict"] != "passed":
        print(f"mutations: HEAD fails its own tests: {baseline['detail']}", file=sys.stderr)
        return 1
    results = []
    for m in chosen:
        r = run_one(m, commit, args.with_goldens, args.timeout)
        results.append(r)
        print(f"{r['verdict']:18s} {r['seconds']:7.1f} s  {m.name}  {r['caught_by']}", flush=True)
    counts = {
        v: sum(r["verdict"] == v for r in results)
        for v in ("caught", "survived", "no longer applies", "error")
    }
    report = provenance(
        what="deliberate bugs, each in a copy of HEAD, the test suite run on each",
        commit=commit,
        goldens=args.with_goldens,
        baseline=baseline,
        counts=counts,
        wall_s=round(time.monotonic() - started, 1),
        mutations=results,
    )
    write_json(args.json, report)
    print(
        f"mutations: {counts['caught']} caught, {len(results) - counts['caught']} not "
        f"(survived, no longer applying or errors); wrote {args.json}"
    )
    return 0 if counts["caught"] == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
