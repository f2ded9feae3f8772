"""The ``hexlab`` command line: a thin front end over the public library API.

Every command is a function ``cmd_<name>(args) -> int`` registered in
:func:`build_parser`. A :class:`~hexlab.errors.HexlabError` (or a bad argument)
becomes one line on stderr and exit code 2; there is no traceback for a user's
mistake.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hexlab.errors import HexlabError


def _robot(args):
    from hexlab.robot import default_robot, load_robot

    return load_robot(args.robot) if getattr(args, "robot", None) else default_robot()


def _gait_arg(text: str):
    """A gait file path, or ``preset:NAME`` for a shipped preset."""
    from hexlab.gait import load_gait, load_preset

    if text.startswith("preset:"):
        return load_preset(text.split(":", 1)[1])
    return load_gait(Path(text))


def cmd_simulate(args) -> int:
    from hexlab.motion import simulate
    from hexlab.summary import extrapolate_path

    robot = _robot(args)
    gait = _gait_arg(args.gait)
    sim = simulate(robot, gait, cycles=args.cycles)
    s = sim.summary
    traj = sim.trajectory
    ends = traj.cycle_ends()
    x0, y0, h0 = traj.x_mm[traj.cycle_start], traj.y_mm[traj.cycle_start], np.deg2rad(traj.heading_deg[traj.cycle_start])
    c, si = np.cos(h0), np.sin(h0)
    ex, ey = traj.x_mm[ends] - x0, traj.y_mm[ends] - y0
    explicit = np.stack([c * ex + si * ey, -si * ex + c * ey], axis=-1)
    predicted = extrapolate_path(s, args.cycles)[0]
    row = {k: v[0] for k, v in s.to_dict().items()}
    report = {
        "gait": gait.name or args.gait,
        "robot": robot.name,
        "cycles": args.cycles,
        "summary": row,
        "lead_in_increments": traj.cycle_start,
        "final_position_mm": explicit[-1].tolist(),
        "final_position_eq16_mm": predicted[-1].tolist(),
        "final_heading_deg": float(traj.heading_deg[-1] - traj.heading_deg[traj.cycle_start]),
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"gait {report['gait']} on robot {robot.name}: {args.cycles} cycle(s), "
          f"{row['increments']} increments per cycle (+{traj.cycle_start} lead-in)")
    print(f"  displacement per cycle   Rho = {row['rho_mm']:.2f} mm  (dx {row['dx_mm']:+.2f}, dy {row['dy_mm']:+.2f})")
    print(f"  direction of movement    {row['direction_deg']:+.2f} deg from straight ahead (left +)")
    print(f"  heading change per cycle {row['heading_change_deg']:+.3f} deg (left +)")
    print(f"  body height              mean {row['height_mean_mm']:.2f} mm, std {row['height_std_mm']:.3f} mm")
    print(f"  steps per cycle (alpha)  {row['steps']}")
    if row["unstable_fraction"] > 0:
        print(f"  unstable poses           {100 * row['unstable_fraction']:.1f} % (the robot would tip)")
    fx, fy = report["final_position_mm"]
    print(f"  after {args.cycles} cycle(s)       x {fx:+.1f} mm, y {fy:+.1f} mm, heading {report['final_heading_deg']:+.2f} deg")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, no usage dump
        raise HexlabError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    from hexlab import __version__

    parser = _Parser(prog="hexlab", description="Evolve and explore hexapod walking gaits (Currie et al. 2010).")
    parser.add_argument("--version", action="version", version=f"hexlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("simulate", help="walk a gait and print its per-cycle motion summary")
    p.add_argument("gait", metavar="GAIT_FILE", help="a .csv/.json gait file, or preset:NAME (tripod, ripple, wave, stand)")
    p.add_argument("--cycles", type=_positive_int, default=1, help="closed cycles to walk (default 1)")
    p.add_argument("--robot", metavar="TOML", help="robot geometry file (default: the CH3-R stand-in)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_simulate)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except HexlabError as err:
        print(f"hexlab: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hexlab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
