"""What the bit-for-bit model cannot do without, on this machine: the C library's trigonometry and the start-up.

Run: ``.venv/bin/python benchmarks/bench_floors.py [--repeats 7] [--json out.json]`` (2 numba threads)

Results must stay bit for bit (``tests/test_kernel_fingerprint.py``), so every
sine, cosine and arctangent the model takes is the C library's (glibc) on the
same argument. This script times those calls alone, on the arguments the model
gives them, beside the kernels that make them (one thread, CPU seconds, best of
``--repeats``):

* ``sin_cos_pair_ns``: ``sin(x)`` and ``cos(x)`` of one angle (LLVM makes the
  pair one ``sincos`` call), over the angles of 100,000 random static poses;
  :func:`hexlab.kinematics.leg_points_kernel` takes 18 pairs per pose.
* ``atan2_ns``: over the walk's ground-frame feet; the paper rule takes one per
  supporting foot per increment (eqs. 13-14).
* ``leg_points_ns``, ``support_all_ns``, ``static_pose_ns``, ``walk_increment_ns``:
  the kernels themselves (the serial batch kernels), per pose or per increment;
* ``walk_support_ns``: the walk's support search (:func:`hexlab.static.choose_support`,
  each pose hinted by the previous one's triangle) on the walk's own feet, per pose;
  ``lead_in_share``: the lead-in's share of the walk's increments;
* ``relaxed_*``: what giving up bit for bit would buy -- the pose's sines and cosines
  by a polynomial the compiler vectorises (fdlibm's; ``relaxed_sin_cos_max_difference``
  from the C library's), its speed, and how far its poses land from the model's (mm, and poses whose support
  triangle or feet on the ground differ);

and how much a second thread adds (``scaling``, wall time, the parallel batch kernels
with ``numba.set_num_threads(1)`` and ``(2)`` in alternation, best of ``--repeats``):
the machine's 2 cores may share more than they show;

and, in fresh processes (median of ``--repeats``, wall time), where start-up goes:
``import numba``, ``import hexlab`` (with its bytecode compiled, and from a copy of its sources
without it, as every command would be where Python may not write it and nothing compiled it),
``import hexlab`` and a first ``evaluate_gaits``
(numba's cache warm), and ``hexlab evolve --generations 1`` from process start to exit, as the
``hexlab`` command ends (:func:`hexlab.cli.run`, ``os._exit`` after the exit handlers) and with the
interpreter torn down as a normal exit does it (``evolve_1_generation_normal_exit_s``).

The bounds in docs/benchmarks.md ("What the goals need") are these figures'
arithmetic; ``tests/test_benchmarks_doc.py`` checks them against the JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import hexlab  # noqa: E402
from hexlab import kinematics, motion, static  # noqa: E402
from hexlab.fileio import atomic_write_text  # noqa: E402
from hexlab.jit import inline, kernel  # noqa: E402


@njit(cache=False)
def _sin_cos(x):
    total = 0.0
    for i in range(x.shape[0]):
        total += math.sin(x[i]) + math.cos(x[i])
    return total


@njit(cache=False)
def _atan2(y, x):
    total = 0.0
    for i in range(x.shape[0]):
        total += math.atan2(y[i], x[i])
    return total


@njit(cache=False)
def _leg_points(rad, geom, out):
    for b in range(rad.shape[0]):
        kinematics.leg_points_kernel(rad[b], geom, out[b])


# What relaxing bit for bit would give: the sines and cosines of a pose by a polynomial the compiler
# can vectorise (fdlibm's __kernel_sin / __kernel_cos coefficients).
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_1T = 6.07710050650619224932e-11
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


@inline
def _sincos_poly(x):
    """sin, cos of ``x`` (the model's angles, |x| < 8 rad) without a call: a two-part pi/2 reduction, fdlibm's kernels."""
    k = math.floor(x * 0.63661977236758134308 + 0.5)
    r = (x - k * _PIO2_1) - k * _PIO2_1T
    z = r * r
    s = r + r * z * (_S[0] + z * (_S[1] + z * (_S[2] + z * (_S[3] + z * (_S[4] + z * _S[5])))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (_C[0] + z * (_C[1] + z * (_C[2] + z * (_C[3] + z * (_C[4] + z * _C[5]))))))
    q = int(k) & 3
    sn = s if q == 0 else c if q == 1 else -s if q == 2 else -c
    cs = c if q == 0 else -s if q == 1 else -c if q == 2 else s
    return sn, cs


@kernel
def _leg_points_poly(angles_rad, geom, tmp, out):
    """:func:`hexlab.kinematics.leg_points_kernel` (no stuck servos) with :func:`_sincos_poly`: not bit for bit."""
    pelvis0, hip0, knee0 = geom[4], geom[5], geom[6]
    for leg in range(6):  # the 18 angles, then their sines and cosines in one loop without a call
        tmp[0, 3 * leg] = geom[7 + leg] + pelvis0 + angles_rad[3 * leg]
        e1 = hip0 + angles_rad[3 * leg + 1]
        tmp[0, 3 * leg + 1] = e1
        tmp[0, 3 * leg + 2] = e1 + knee0 + angles_rad[3 * leg + 2]
    for i in range(18):
        tmp[1, i], tmp[2, i] = _sincos_poly(tmp[0, i])
    for leg in range(6):
        femur, tibia = kinematics._leg_lengths(geom, leg)
        kinematics.leg_from_trig(geom, leg, femur, tibia, tmp[2, 3 * leg], tmp[1, 3 * leg], tmp[2, 3 * leg + 1],
                                 tmp[1, 3 * leg + 1], tmp[2, 3 * leg + 2], tmp[1, 3 * leg + 2], out)


@njit(cache=False)
def _leg_points_relaxed(rad, geom, out):
    tmp = np.empty((3, 18))
    for b in range(rad.shape[0]):
        _leg_points_poly(rad[b], geom, tmp, out[b])


@njit(cache=False)
def _static_relaxed(rad, geom, triangles, body, local, support, tri, scalars, stable):
    tmp, work = np.empty((3, 18)), np.empty((16, 20))
    for b in range(rad.shape[0]):
        _leg_points_poly(rad[b], geom, tmp, body[b])
        scalars[b, 0], scalars[b, 1], scalars[b, 2], scalars[b, 3], stable[b] = static.solve_support_kernel(
            body[b], triangles, local[b], support[b], tri[b], work)


@njit(cache=False)
def _support_walk(feet, first):
    """:func:`hexlab.static.choose_support` on the walk's feet, each pose hinted by the one before, as the walk does."""
    total = 0.0
    hint = -1
    for p in range(feet.shape[0]):
        if first[p]:  # a walk's first pose: nothing hints
            hint = -1
        t, nx, ny, nz, c, ok = static.choose_support(feet[p], hint)
        hint = t
        total += c
    return total


@njit(cache=False)
def _support_all(feet, work):
    total = 0.0
    for b in range(feet.shape[0]):
        total += static.choose_support_all(feet[b], work)[4]
    return total


def _static_outputs(n: int) -> tuple[np.ndarray, ...]:
    """The output arrays of the static batch kernels for ``n`` poses: body, local, support, triangle, scalars, stable."""
    return (np.empty((n, 6, 4, 3)), np.empty((n, 6, 4, 3)), np.empty((n, 6), dtype=np.bool_),
            np.empty((n, 3), dtype=np.int64), np.empty((n, 4)), np.empty(n, dtype=np.bool_))


def _best_ns(job, count: int, repeats: int) -> float:
    job()
    times = []
    for _ in range(repeats):
        start = time.process_time()
        job()
        times.append(time.process_time() - start)
    return min(times) / count * 1e9


def _pose_angles(robot, rad: np.ndarray) -> np.ndarray:
    """The 18 angles per pose whose sine and cosine ``leg_points_kernel`` takes: ``a, e1, e2`` of each leg (rad)."""
    geom = robot.kernel_params
    pelvis0, hip0, knee0 = geom[4], geom[5], geom[6]
    g, h, k = rad[:, 0::3], rad[:, 1::3], rad[:, 2::3]
    e1 = hip0 + h
    return np.ascontiguousarray(np.stack([geom[7:13] + pelvis0 + g, e1, e1 + knee0 + k], axis=-1).ravel())


def kernels(repeats: int) -> dict[str, float]:
    robot = hexlab.default_robot()
    n = 100_000
    rad, _ = static.as_angle_batch(robot.states_to_angles(np.random.default_rng(0).integers(0, 20, (n, 18))))
    angles = _pose_angles(robot, rad)
    gaits = np.random.default_rng(3).integers(0, 20, (100, 18, 9))
    walk = [hexlab.simulate(robot, g).trajectory for g in gaits]
    feet = np.concatenate([t.points[:, :, 3, :2][t.support] for t in walk])  # supporting feet, world frame
    fy, fx = np.ascontiguousarray(feet[:, 1]), np.ascontiguousarray(feet[:, 0])
    out = np.empty((n, 6, 4, 3))
    outs = _static_outputs(n)
    geom = robot.kernel_params
    _leg_points(rad, geom, out)
    feet_of_poses = np.ascontiguousarray(out[:, :, 3])
    relaxed = _static_outputs(n)
    static._static_serial(rad, geom, static._TRIANGLES, *outs)
    _static_relaxed(rad, geom, static._TRIANGLES, *relaxed)
    increments = sum(len(t) - 1 for t in walk)  # lead-in and one cycle, as evaluate_gaits walks
    walk_feet = np.ascontiguousarray(np.concatenate(
        [hexlab.leg_points(robot, robot.states_to_angles(t.states))[:, :, 3] for t in walk]))  # body frame
    first = np.zeros(walk_feet.shape[0], dtype=np.bool_)
    first[np.cumsum([0] + [len(t) for t in walk[:-1]])] = True
    walk_args = (gaits, *motion._kernel_args(robot), motion.MOTION_RULES["paper"],
                 np.empty((len(gaits), 6)), np.empty((len(gaits), 3), dtype=np.int64))
    return {
        "sin_cos_pair_ns": _best_ns(lambda: _sin_cos(angles), angles.shape[0], repeats),
        "atan2_ns": _best_ns(lambda: _atan2(fy, fx), fx.shape[0], repeats),
        "leg_points_ns": _best_ns(lambda: _leg_points(rad, geom, out), n, repeats),
        "support_all_ns": _best_ns(lambda: _support_all(feet_of_poses, static.support_work()), n, repeats),
        "static_pose_ns": _best_ns(lambda: static._static_serial(rad, geom, static._TRIANGLES, *outs), n, repeats),
        "walk_increment_ns": _best_ns(
            lambda: motion._evaluate_serial(*walk_args), increments, repeats),
        "walk_support_ns": _best_ns(lambda: _support_walk(walk_feet, first), walk_feet.shape[0], repeats),
        "lead_in_share": sum(t.cycle_start for t in walk) / increments,
        "supporting_feet_per_increment": float(sum(t.support[1:].sum() for t in walk) / increments),
        "increments_per_evaluation": increments / len(walk),
        "relaxed_leg_points_ns": _best_ns(lambda: _leg_points_relaxed(rad, geom, out), n, repeats),
        "relaxed_static_pose_ns": _best_ns(lambda: _static_relaxed(rad, geom, static._TRIANGLES, *relaxed), n, repeats),
        "relaxed_max_point_difference_mm": float(np.abs(relaxed[1] - outs[1]).max()),
        "relaxed_poses_with_another_triangle": int(np.any(relaxed[3] != outs[3], axis=1).sum()),
        "relaxed_poses_with_other_support": int(np.any(relaxed[2] != outs[2], axis=1).sum()),
        "relaxed_sin_cos_max_difference": _max_difference(angles),
    }


def _max_difference(angles: np.ndarray) -> float:
    """The largest absolute difference of :func:`_sincos_poly` from the C library's sin and cos (1 ulp of 1 is 2.2e-16)."""
    poly = np.array([_sincos_poly.py_func(x) for x in angles[:200_000]])
    libm = np.array([(math.sin(x), math.cos(x)) for x in angles[:200_000]])
    return float(np.abs(poly - libm).max())


def scaling(repeats: int) -> dict[str, float]:
    """Wall-time speed-up of 2 numba threads over 1 on the parallel batch kernels (static poses, the walk)."""
    import numba

    robot = hexlab.default_robot()
    rad, _ = static.as_angle_batch(robot.states_to_angles(np.random.default_rng(0).integers(0, 20, (100_000, 18))))
    n = rad.shape[0]
    outs = _static_outputs(n)
    gaits = np.random.default_rng(3).integers(0, 20, (1000, 18, 9))
    walk_args = (gaits, *motion._kernel_args(robot), motion.MOTION_RULES["paper"],
                 np.empty((len(gaits), 6)), np.empty((len(gaits), 3), dtype=np.int64))
    jobs = {"static": lambda: static._static_parallel(rad, robot.kernel_params, static._TRIANGLES, *outs),
            "walk": lambda: motion._evaluate_parallel(*walk_args)}
    best = {(job, threads): math.inf for job in jobs for threads in (1, 2)}
    for job in jobs.values():
        job()
    for _ in range(repeats):
        for threads in (1, 2):
            numba.set_num_threads(threads)
            for name, job in jobs.items():
                start = time.perf_counter()
                job()
                best[name, threads] = min(best[name, threads], time.perf_counter() - start)
    return {f"{name}_2_threads_over_1": best[name, 1] / best[name, 2] for name in jobs}


def _fresh(commands: dict, repeats: int) -> dict[str, float]:
    """Median wall time (s) of each ``commands[name](i)``, a fresh process each, the commands in turn, over
    ``repeats`` rounds after one that fills caches."""
    times: dict[str, list[float]] = {name: [] for name in commands}
    for i in range(repeats + 1):
        for name, command in commands.items():
            start = time.perf_counter()
            subprocess.run(command(i), check=True, capture_output=True, cwd=ROOT)
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t[1:]) for name, t in times.items()}


def start_up(repeats: int) -> dict[str, float]:
    py = sys.executable
    first = ("import numpy as np, hexlab; "
             "hexlab.evaluate_gaits(hexlab.default_robot(), np.random.default_rng(0).integers(0, 20, (100, 18, 9)))")
    normal_exit = "import sys; from hexlab.cli import main; sys.exit(main())"  # the interpreter torn down at exit
    with tempfile.TemporaryDirectory() as tmp:
        def evolve(name: str) -> list[str]:
            return ["evolve", "--generations", "1", "--seed", "1", "--quiet", "--out", os.path.join(tmp, name)]

        # hexlab's sources without their bytecode, as an editable install leaves them where
        # PYTHONDONTWRITEBYTECODE is set (.ci/setup compiles them)
        shutil.copytree(ROOT / "hexlab", Path(tmp, "src", "hexlab"), ignore=shutil.ignore_patterns("__pycache__"))
        no_bytecode = (f"import sys; sys.dont_write_bytecode = True; sys.path.insert(0, {os.path.join(tmp, 'src')!r}); "
                       f"import hexlab; assert hexlab.__file__.startswith({tmp!r})")

        return _fresh({
            "python_s": lambda i: [py, "-c", "pass"],
            "import_numba_s": lambda i: [py, "-c", "import numba"],
            "import_hexlab_s": lambda i: [py, "-c", "import hexlab"],
            "import_hexlab_without_its_bytecode_s": lambda i: [py, "-c", no_bytecode],
            "first_evaluation_s": lambda i: [py, "-c", first],
            "evolve_1_generation_s": lambda i: [py, "-m", "hexlab", *evolve(f"run{i}")],
            "evolve_1_generation_normal_exit_s": lambda i: [py, "-c", normal_exit, *evolve(f"old{i}")],
        }, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    import numba

    if numba.config.NUMBA_NUM_THREADS != 2:
        raise SystemExit("run with 2 numba threads (NUMBA_NUM_THREADS unset on a 2-core machine, or 2)")
    doc = {"kernels": kernels(args.repeats), "scaling": scaling(args.repeats), "start_up": start_up(args.repeats),
           "load_average": os.getloadavg(), "repeats": args.repeats}
    text = json.dumps(doc, indent=2) + "\n"
    print(text, end="")
    if args.json:
        atomic_write_text(args.json, text)


if __name__ == "__main__":
    main()
