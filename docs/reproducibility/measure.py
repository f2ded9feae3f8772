"""Measure that hexlab's numbers do not depend on the machine's floating-point code paths.

    python docs/reproducibility/measure.py                 # writes docs/reproducibility/numerics.json
    python docs/reproducibility/measure.py --quick --json F # fewer gaits and generations (what the test runs)
    python docs/reproducibility/measure.py --render        # only re-render docs/reproducibility.md's tables

Three layers of code below Python pick their floating-point instructions by the
CPU they run on: the C library's ``sin``/``cos``/``atan2`` (glibc has separate FMA
builds), numpy's SIMD loops (dispatched by CPU feature level: baseline, AVX2,
AVX-512) and numba's machine code (compiled for the host CPU). Since model
version 2 the model, the fitness and the GA use none of the first two and no
operation whose rounding the third can change (hexlab.trig, hexlab.numerics).
Each layer can be made to act as on another CPU through an environment
variable, so this script runs the same workload in a child process per variant
and compares every output with this host's, bit by bit; ``--versus REV`` also
compares this model with the kernels of git revision REV on this host (how far
a model version moved the numbers).

The workload: 20,000 random static poses, the cycle summaries and ``paper``
fitness of 3,000 random gaits (each motion rule) and of 3,000 gaits near the
presets, and ``paper`` GA runs (population 100). Nothing here is a timing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "numerics.json"

_NUMPY_AVX512 = "X86_V4 AVX512_ICL AVX512_SPR"  # numpy's AVX-512 dispatch targets (numpy 2.x)
#: name -> (what it stands for, environment it runs in). Each stands for a machine of another kind.
VARIANTS = {
    "host": ("this machine as it is", {}),
    "numpy_avx2": ("numpy's SIMD loops for an AVX2 CPU without AVX-512 (x86-64-v3)",
                   {"NPY_DISABLE_CPU_FEATURES": _NUMPY_AVX512}),
    "numpy_baseline": ("numpy's SIMD loops for an x86-64-v2 CPU (no AVX2, no FMA)",
                       {"NPY_DISABLE_CPU_FEATURES": f"X86_V3 {_NUMPY_AVX512}"}),
    "libm_no_fma": ("the C library's builds for a CPU without AVX2 and FMA",
                    {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}),
    "numba_generic": ("numba's machine code for a generic x86-64 CPU", {"NUMBA_CPU_NAME": "generic"}),
    "numba_znver3": ("numba's machine code for an AMD Zen 3 CPU (AVX2, no AVX-512)", {"NUMBA_CPU_NAME": "znver3"}),
    "all_at_once": ("an x86-64-v2 machine: the C library without FMA, numpy's baseline loops and generic numba code",
                    {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA",
                     "NPY_DISABLE_CPU_FEATURES": f"X86_V3 {_NUMPY_AVX512}", "NUMBA_CPU_NAME": "generic"}),
}


def _workload(quick: bool, package: str = "hexlab") -> dict[str, np.ndarray]:
    """Every output the comparison looks at, by name (run in the child), computed by ``package``."""
    import importlib

    hexlab = importlib.import_module(package)
    evolution = importlib.import_module(f"{package}.evolution")
    make_evaluator = importlib.import_module(f"{package}.runs").make_evaluator

    robot = hexlab.default_robot()
    n_gaits, n_poses = (300, 2000) if quick else (3000, 20000)
    seeds, generations = ((1,), 30) if quick else ((1, 2, 3), 700)
    out: dict[str, np.ndarray] = {}
    pose = hexlab.static_pose(robot, np.random.default_rng(7).uniform(-45.0, 45.0, (n_poses, 18)))
    for f in ("points", "normal", "tilt_deg", "tilt_direction_deg", "height_mm"):
        out[f"static.{f}"] = getattr(pose, f)
    out["static.triangle"] = pose.triangle
    out["static.support"] = pose.support
    base = np.stack([hexlab.load_preset(p).states for p in ("tripod", "ripple", "wave")])
    rng = np.random.default_rng(3)
    near = base[rng.integers(0, 3, n_gaits)]
    near = np.clip(near + (rng.random(near.shape) < 0.1) * rng.integers(-2, 3, near.shape), 0, 19)
    sets = {"random_paper": (np.random.default_rng(1).integers(0, 20, (n_gaits, 18, 9)), "paper"),
            "random_rigid": (np.random.default_rng(2).integers(0, 20, (n_gaits, 18, 9)), "rigid"),
            "near_presets": (near, "paper")}
    for name, (luts, rule) in sets.items():
        s = hexlab.evaluate_gaits(robot, luts, rule)
        for f in s.__dataclass_fields__:
            out[f"walk_{name}.{f}"] = getattr(s, f)
        out[f"fitness_{name}"] = make_evaluator(robot, "paper", readings={"motion_rule": rule})(luts)
    for seed in seeds:
        ga = evolution.GeneticAlgorithm(evolution.GAConfig(generations=generations), make_evaluator(robot, "paper"),
                                        seed=seed)
        history = []
        for state in ga.run():
            history.append(state.population)
        out[f"ga_seed{seed}.populations"] = np.stack(history)
        out[f"ga_seed{seed}.fitness"] = state.fitness
        out[f"ga_seed{seed}.best"] = np.array([h.best for h in state.history])
    return out


def compare(host: dict[str, np.ndarray], other: dict[str, np.ndarray]) -> dict[str, dict]:
    """Per output: how many values differ from the host's and by how much (``max_abs`` in the output's unit)."""
    rows = {}
    for name, a in host.items():
        b = other[name]
        if name.endswith(".populations"):  # the GA's choices: the first generation whose population differs
            differ = np.nonzero((a != b).reshape(a.shape[0], -1).any(axis=1))[0]
            rows[name] = {"generations": int(a.shape[0]),
                          "first_differing_generation": int(differ[0]) if differ.size else None,
                          "genes": int(a[-1].size), "last_generation_genes_differ": int(np.count_nonzero(a[-1] != b[-1]))}
            continue
        same = (a == b) | (np.isnan(a) & np.isnan(b)) if a.dtype.kind == "f" else a == b
        row = {"values": int(a.size), "differ": int(a.size - np.count_nonzero(same))}
        if a.dtype.kind == "f":
            row["max_abs"] = float(np.nanmax(np.abs(a - b))) if a.size else 0.0
            if name.endswith(".best"):
                row["last_abs"] = float(abs(a[-1] - b[-1]))
        rows[name] = row
    return rows


def _run_child(env: dict[str, str], quick: bool, cache: str | None, versus: str | None = None) -> dict[str, np.ndarray]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.npz"
        full = {**os.environ, **env}
        if cache:
            full["NUMBA_CACHE_DIR"] = cache
        cmd = [sys.executable, __file__, "--child", str(out)] + (["--quick"] if quick else []) \
            + (["--child-versus", versus] if versus else [])
        subprocess.run(cmd, env=full, check=True)
        with np.load(out) as z:
            return {k: z[k] for k in z.files}


#: The variants a quick run (the test suite's) measures: none recompiles the kernels.
QUICK_VARIANTS = ("numpy_avx2", "numpy_baseline", "libm_no_fma")


def measure(quick: bool = False, versus: str | None = None) -> dict:
    """Run the workload under every variant; return the comparison with the host (what numerics.json holds)."""
    import hexlab
    from hexlab.numerics import MODEL_VERSION, numerics

    names = QUICK_VARIANTS if quick else [n for n in VARIANTS if n != "host"]
    host = _run_child({}, quick, None)
    result = {"quick": quick, "hexlab_version": hexlab.__version__, "model_version": MODEL_VERSION,
              "machine": platform.machine(), "host_numerics": numerics(), "variants": {}}
    for name in names:
        what, env = VARIANTS[name]
        with tempfile.TemporaryDirectory() as cache:  # numba variants compile afresh
            other = _run_child(env, quick, cache if "NUMBA_CPU_NAME" in env else None)
        result["variants"][name] = {"what": what, "env": env, "outputs": compare(host, other)}
    if versus:
        result["versus"] = {"revision": versus, "outputs": compare(host, _run_child({}, quick, None, versus))}
    return result


DOC = HERE.parent / "reproducibility.md"
_WALK_COUNTS = (".steps", ".increments", ".unstable_fraction")
_GROUPS = {  # table row -> the outputs it sums up, by name prefix (or suffix, when it starts with ".")
    "static poses: points, normal, tilt, height (mm, deg)": ("static.points", "static.normal", "static.tilt",
                                                             "static.height"),
    "static poses: support triangle, feet on the ground": ("static.triangle", "static.support"),
    "walk summaries: displacement, heading, height, slide (mm, deg)": ("walk_",),
    "walk summaries: steps, increments, unstable share": _WALK_COUNTS,
    "`paper` fitness of the same gaits": ("fitness_",),
}


def _matches(name: str, keys: tuple[str, ...]) -> bool:
    return any(name.startswith(k) or (k.startswith(".") and name.endswith(k)) for k in keys)


def render(result: dict) -> str:
    """The tables of docs/reproducibility.md's measurement, from a :func:`measure` result."""
    variants = result["variants"]
    names = list(variants)
    lines = ["| output | " + " | ".join(f"`{n}`" for n in names) + " |",
             "|---|" + "---|" * len(names)]
    for label, keys in _GROUPS.items():
        cells = []
        for n in names:
            rows = {k: r for k, r in variants[n]["outputs"].items() if _matches(k, keys) and "values" in r
                    and (keys is _WALK_COUNTS or not _matches(k, _WALK_COUNTS))}
            total = sum(r["values"] for r in rows.values())
            differ = sum(r["differ"] for r in rows.values())
            worst = max((r.get("max_abs", 0.0) for r in rows.values()), default=0.0)
            cells.append(f"{differ:,} of {total:,} differ" + (f", by at most {worst:.1e}" if differ and
                                                              any("max_abs" in r for r in rows.values()) else ""))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    seeds = sorted({k.split(".")[0] for k in variants[names[0]]["outputs"] if k.startswith("ga_seed")})
    for seed in seeds:
        cells = []
        for n in names:
            out = variants[n]["outputs"]
            pop, best = out[f"{seed}.populations"], out[f"{seed}.best"]
            first = pop["first_differing_generation"]
            if first is None:
                cells.append(f"same population in all {pop['generations'] - 1} generations")
            else:
                cells.append(f"population differs from generation {first}; at the end {pop['last_generation_genes_differ']:,}"
                             f" of {pop['genes']:,} genes")
            cells[-1] += (f"; best fitness {best['differ']} of {best['values']} generations differ, by at most "
                          f"{best['max_abs']:.1e}" if best["differ"] else "; best fitness identical")
        generations = variants[names[0]]["outputs"][f"{seed}.populations"]["generations"] - 1
        lines.append(f"| `paper` GA, seed {int(seed[7:])}, {generations} generations | " + " | ".join(cells) + " |")
    lines += ["", "| variant | stands for | environment |", "|---|---|---|"]
    for n in names:
        env = " ".join(f"`{k}={v}`" for k, v in variants[n]["env"].items())
        lines.append(f"| `{n}` | {variants[n]['what']} | {env} |")
    return "\n".join(lines)


def render_versus(result: dict) -> str:
    """The table of how far this model version moved the numbers from the kernels of ``result["versus"]``."""
    versus = result["versus"]
    lines = [f"| output | this model against `{versus['revision']}` (model version 1), on this host |",
             "|---|---|"]
    outputs = versus["outputs"]
    for label, keys in _GROUPS.items():
        rows = {k: r for k, r in outputs.items() if _matches(k, keys) and "values" in r
                and (keys is _WALK_COUNTS or not _matches(k, _WALK_COUNTS))}
        total, differ = sum(r["values"] for r in rows.values()), sum(r["differ"] for r in rows.values())
        worst = max((r.get("max_abs", 0.0) for r in rows.values()), default=0.0)
        lines.append(f"| {label} | {differ:,} of {total:,} differ" + (
            f", by at most {worst:.1e}" if differ and any("max_abs" in r for r in rows.values()) else "") + " |")
    for seed in sorted({k.split(".")[0] for k in outputs if k.startswith("ga_seed")}):
        pop, best = outputs[f"{seed}.populations"], outputs[f"{seed}.best"]
        first = pop["first_differing_generation"]
        lines.append(f"| `paper` GA, seed {int(seed[7:])}, {pop['generations'] - 1} generations | "
                     + ("same populations" if first is None else f"populations part at generation {first}")
                     + (f"; best fitness of the last generation moves by {best['last_abs']:.2g}" if "last_abs" in best
                        else "") + " |")
    return "\n".join(lines)


def variants_table(path: Path) -> str:
    """docs/reproducibility.md's block: :func:`render` of the measurement in ``path`` (hexlab.docblocks)."""
    return render(json.loads(Path(path).read_text()))


def variant_count(path: Path) -> str:
    """The README's figure: how many variants the measurement in ``path`` found identical, in words."""
    result = json.loads(Path(path).read_text())
    same = 0
    for variant in result["variants"].values():
        rows = variant["outputs"].values()
        same += all(r["first_differing_generation"] is None if "generations" in r else r["differ"] == 0 for r in rows)
    words = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
    return words[same] if same < len(words) else f"{same:,}"


def versus_table(path: Path) -> str:
    """docs/reproducibility.md's block: :func:`render_versus` of the measurement in ``path`` (hexlab.docblocks)."""
    return render_versus(json.loads(Path(path).read_text()))


def write_doc() -> None:
    """Re-render docs/reproducibility.md's blocks from the committed file."""
    from hexlab.docblocks import write_pages

    write_pages([DOC])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="300 gaits, 2,000 poses, one 30-generation GA; "
                        f"only the variants {', '.join(QUICK_VARIANTS)}")
    parser.add_argument("--versus", metavar="REV", help="also compare with the kernels of git revision REV")
    parser.add_argument("--json", type=Path, default=OUT, help=f"where to write (default {OUT.name})")
    parser.add_argument("--render", action="store_true", help=f"only re-render {DOC.name} from {OUT.name}")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--child-versus", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        package = "hexlab"
        if args.child_versus:
            sys.path.insert(0, str(HERE.parents[1] / "benchmarks"))
            from baseline import load_baseline

            package = load_baseline(args.child_versus).__name__
        np.savez(args.child, **_workload(args.quick, package))
        return
    from hexlab.fileio import atomic_write_text

    if not args.render:
        atomic_write_text(args.json, json.dumps(measure(args.quick, args.versus), indent=1) + "\n")
        print(f"wrote {args.json}")
    if args.json == OUT:
        write_doc()
        print(f"rendered {DOC}")


if __name__ == "__main__":
    main()
