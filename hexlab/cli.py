"""The ``hexlab`` command line: a thin front end over the public library API.

Every command is a function ``cmd_<name>(args) -> int`` registered in
:func:`build_parser`. A :class:`~hexlab.errors.HexlabError` (or a bad argument)
becomes one line on stderr and exit code 2; there is no traceback for a user's
mistake.
"""

from __future__ import annotations

import argparse
import atexit
import difflib
import json
import math
import os
import re
import signal
import socket
import sys
import threading
import time
from pathlib import Path

from hexlab.errors import HexlabError, InvalidInputError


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
    explicit = traj.cycle_positions()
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
    print(f"  stance-foot slide        {row['slide_mm']:.1f} mm per cycle (feet down in both poses, summed)")
    if row["unstable_fraction"] > 0:
        print(f"  unstable poses           {100 * row['unstable_fraction']:.1f} % (the robot would tip)")
    fx, fy = report["final_position_mm"]
    print(f"  after {args.cycles} cycle(s)       x {fx:+.1f} mm, y {fy:+.1f} mm, heading {report['final_heading_deg']:+.2f} deg")
    return 0


def _check_port_free(port: int, host: str = "127.0.0.1") -> None:
    """HexlabError if ``host:port`` cannot be listened on (taken, not allowed, or not this machine's address).

    Checked as the server binds (``SO_REUSEADDR``, as Tornado does): the connections of a server
    stopped a moment ago wait in TIME_WAIT for about a minute, and they do not keep a new server out.
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
        except OSError as err:
            taken = "already in use" if err.errno in (98, 48) else err.strerror
            raise HexlabError(f"port {port} on {host}: {taken}; choose another with --port N") from None


def cmd_app(args) -> int:
    """Serve the app in this process (apps/serve.py): the model is prepared in a thread while the server starts.

    (The server used to replace this process, and the first page visit waited for the whole
    preparation; now it mostly happens before anyone opens the page, with a line per step here.)
    """
    from hexlab.extras import require

    root = Path(__file__).resolve().parent.parent
    entry = root / "apps" / "hexlab_app.py"
    if not entry.is_file():
        raise HexlabError(f"the app is not installed here (no {entry}); run from a clone of the hexlab repository")
    require("app", "hexlab app")
    host = _class_settings(args)
    _check_port_free(args.port, host)
    if args.class_size:
        print(f"hexlab app: serving a class of {args.class_size} on http://{host}:{args.port}  (Ctrl-C stops it)",
              file=sys.stderr)
        for address in _addresses(host):
            print(f"hexlab app: students join with http://{address}:{args.port}/?join={os.environ['HEXLAB_CLASS_TOKEN']}",
                  file=sys.stderr)
        evolutions = (f"on the Dask cluster at {args.scheduler}" if args.scheduler else
                      f"in {os.environ['HEXLAB_APP_WORKERS']} worker processes (one per core), in turns")
        print(f"hexlab app: evolutions run {evolutions}", file=sys.stderr, flush=True)
    else:
        print(f"hexlab app: http://127.0.0.1:{args.port}  (Ctrl-C stops it)", file=sys.stderr, flush=True)
    os.chdir(root)  # Streamlit reads .streamlit/config.toml from the working folder
    sys.path.insert(0, str(entry.parent))  # the page scripts' folder (Streamlit puts it there too): one `prepare`
    import importlib

    return importlib.import_module("serve").serve(str(entry), port=args.port, address=host)


_TOKEN = re.compile(r"[A-Za-z0-9_-]{6,64}")


def _class_settings(args) -> str:
    """Check ``--class``'s companions; put the class's settings where the app reads them; the host to serve on.

    Without ``--class`` the app serves this machine only (127.0.0.1) and takes none of them.
    """
    import secrets

    if not args.class_size:
        given = [flag for flag, value in (("--host", args.host), ("--token", args.token), ("--workers", args.workers),
                                          ("--scheduler", args.scheduler)) if value is not None]
        if given:
            raise InvalidInputError(f"{given[0]} is for a class server: add --class N (the most students at once)")
        return "127.0.0.1"
    if args.host is None:
        raise InvalidInputError("--class needs --host: the address students reach this machine at (this machine's "
                                "network address, or 0.0.0.0 for all of them; 127.0.0.1 serves this machine only)")
    if args.workers is not None and args.scheduler is not None:
        raise InvalidInputError("--workers and --scheduler exclude each other: evolutions run here or on the cluster")
    if args.scheduler is not None and not re.fullmatch(r"(tcp|tls|inproc|ws|wss)://\S+", args.scheduler):
        raise InvalidInputError(f"--scheduler: expected a Dask scheduler address such as tcp://10.0.0.5:8786, "
                                f"got {args.scheduler!r}")
    token = args.token if args.token is not None else secrets.token_urlsafe(9)
    if not _TOKEN.fullmatch(token):
        raise InvalidInputError("--token: expected 6 to 64 letters, digits, '-' or '_' (it goes into the join link)")
    os.environ.update({"HEXLAB_CLASS_TOKEN": token, "HEXLAB_CLASS_SIZE": str(args.class_size)})
    if args.scheduler is not None:
        os.environ["HEXLAB_APP_SCHEDULER"] = args.scheduler
    else:
        os.environ["HEXLAB_APP_WORKERS"] = str(args.workers or os.cpu_count() or 1)
    return args.host


def _addresses(host: str) -> list[str]:
    """The addresses to put in the join link: ``host``, or for a wildcard this machine's network addresses."""
    if host not in ("0.0.0.0", "::"):
        return [host]
    try:
        found = {info[4][0] for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET)}
    except OSError:
        found = set()
    return sorted(a for a in found if not a.startswith("127.")) or ["THIS-MACHINE'S-ADDRESS"]


def _int_at_least(minimum: int, what: str, digits: int = 18):
    """An argparse type: an integer >= ``minimum`` of at most ``digits`` digits, else a one-line error naming ``what``."""

    def parse(text: str) -> int:
        if len(text.strip().lstrip("+-")) > digits:
            raise argparse.ArgumentTypeError(f"expected a {what} integer of at most {digits} digits, "
                                             f"got {len(text.strip().lstrip('+-')):,} characters")
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {_shown(text)!r}")
        return value

    return parse


def _shown(text: str) -> str:
    """A user's argument cut to something a one-line message can quote."""
    from hexlab.fileio import printable

    return printable(text, 40)


_positive_int = _int_at_least(1, "positive")
_nonnegative_int = _int_at_least(0, "non-negative")


def _seed(text: str) -> int:
    """An argparse type: a run seed, 0..2**128 - 1 (what a record keeps; a drawn seed has 128 bits)."""
    from hexlab.evolution import MAX_SEED

    value = _int_at_least(0, "non-negative", 39)(text)
    if value > MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is at most 2**128 - 1, got {_shown(text)!r}")
    return value


def _finite_float(text: str) -> float:
    """An argparse type: a finite number (``nan`` and ``inf`` are refused)."""
    try:
        value = float(text) if len(text) <= 100 else None
    except ValueError:
        value = None
    if value is None or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {_shown(text)!r}")
    return value


def _positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {_shown(text)!r}")
    return value


def _path_arg(text: str) -> str:
    """An argparse type: a file or folder name, not empty (an empty one meant the working folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file or folder name, got an empty one")
    return text


def _port(text: str) -> int:
    """An argparse type: a TCP port 1..65535."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port 1..65535, got {text!r}")
    return value


class UsageError(HexlabError):
    """A command line argparse refused; ``usage`` is the usage line(s) to print before it (or empty)."""

    def __init__(self, message: str, usage: str = ""):
        super().__init__(message)
        self.usage = usage


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line (usage before it when it helps), exit 2
        where = self.prog.removeprefix("hexlab").strip()
        choice = re.match(r"argument (\S+): invalid choice: '(.*?)' \(choose from (.*)\)$", message)
        if choice:
            options = re.findall(r"'([^']*)'", choice.group(3)) or [o.strip() for o in choice.group(3).split(",")]
            what = {"COMMAND": "command", "TARGET": "target"}.get(choice.group(1), choice.group(1))
            close = difflib.get_close_matches(choice.group(2), options, n=1, cutoff=0.6)
            message = (f"unknown {what} {choice.group(2)!r}" + (f"; did you mean {close[0]!r}?" if close else "")
                       + f" (choose from {', '.join(options)})")
            raise UsageError(f"{where}: {message}" if where else message)
        unknown = re.match(r"unrecognized arguments: (\S+)", message)
        if unknown and unknown.group(1).startswith("-"):
            close = difflib.get_close_matches(unknown.group(1), sorted(self._all_options()), n=1, cutoff=0.6)
            message += f"; did you mean {close[0]!r}?" if close else ""
        usage = self.format_usage().strip() if "required" in message else ""
        raise UsageError(f"{where}: {message}" if where else message, usage)

    def _all_options(self) -> set[str]:
        """Option strings of this parser and of every sub-command's parser."""
        found = set(self._option_string_actions)
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                for parser in action.choices.values():
                    found |= parser._all_options()
        return found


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

    p = sub.add_parser("app", help="launch the Streamlit app on http://127.0.0.1 (local only), or serve a class")
    p.add_argument("--port", type=_port, default=8501, help="port 1..65535 (default 8501)")
    p.add_argument("--class", dest="class_size", type=_int_at_least(1, "positive"), metavar="N",
                   help="serve a class: at most N sessions at once, each let in by a join link (docs/teaching.md)")
    p.add_argument("--host", help="with --class: the address to serve on (this machine's network address, or 0.0.0.0)")
    p.add_argument("--token", help="with --class: the join token (default: a new random one, printed)")
    p.add_argument("--workers", type=_int_at_least(1, "positive"), metavar="K",
                   help="with --class: evolution worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="with --class: run the evolutions on this Dask cluster instead (tcp://host:port)")
    p.set_defaults(func=cmd_app)
    _add_evolution_commands(sub)
    _add_robot_commands(sub)
    _add_study_commands(sub)
    _add_design_command(sub)
    _add_illumination_commands(sub)
    _add_lesson_commands(sub)
    return parser


# ---------------------------------------------------------------- evolution commands (issue 3)


def _param(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` for a strategy parameter; VALUE is parsed as JSON (numbers, true/false), bounded."""
    from hexlab.fileio import argument_value

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {_shown(text)!r}")
    try:
        return key, argument_value(value, _shown(key))
    except InvalidInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _transfer(args):
    """``--transfer METHOD`` and its ``--transfer-param NAME=VALUE`` settings as a TransferConfig (None: the model alone)."""
    from hexlab.transfer import TransferConfig

    settings = dict(args.transfer_param)
    if settings and args.transfer in (None, "none"):
        raise InvalidInputError("--transfer-param needs --transfer envelope, transferability or mujoco")
    if "method" in settings:
        raise InvalidInputError("--transfer-param method=...: give the method with --transfer")
    if args.transfer in (None, "none"):
        return None
    try:
        config = TransferConfig.from_dict({"method": args.transfer, **settings})
    except InvalidInputError as err:
        raise InvalidInputError(f"--transfer-param: {err}") from None
    unused = sorted(set(settings) - set(config.used()))
    if unused:
        raise InvalidInputError(f"--transfer-param {unused[0]}: transfer method {args.transfer!r} does not use it "
                                f"(it uses {', '.join(k for k in config.used() if k != 'method') or 'nothing'})")
    return config


def _transfer_options(p) -> None:
    from hexlab.transfer import METHODS

    p.add_argument("--transfer", choices=METHODS, default=None,
                   help="make the gaits walk in MuJoCo too: envelope (scored under perturbed models, Jakobi 1997), "
                        "transferability (a few elites replayed in MuJoCo, a GP learns where the model is wrong; "
                        "Koos et al. 2013) or mujoco (every evaluation in MuJoCo, within a budget); default none")
    p.add_argument("--transfer-param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="a setting of the transfer method, e.g. --transfer-param models=16 --transfer-param "
                        "aggregate=worst (repeatable; the settings: docs/transfer.md)")


_GA_FLAGS = {"population_size": "--population", "crossover_rate": "--crossover-rate", "mutants": "--mutants",
             "genes_per_mutant": "--genes-per-mutant", "generations": "--generations",
             "target_fitness": "--target-fitness", "stagnation": "--stagnation", "wall_time_s": "--wall-time"}


def _ga_config(args):
    """The GA settings of ``evolve``'s flags; a refused setting is named by its flag, and said to be the default
    when the user did not give it (``--population 2`` refuses the default 5 mutants)."""
    from hexlab.evolution import GAConfig

    given = {field: getattr(args, flag[2:].replace("-", "_")) for field, flag in _GA_FLAGS.items()}
    try:
        return GAConfig(**{k: v for k, v in given.items() if v is not None})
    except InvalidInputError as err:
        message = str(err)
        for field, flag in _GA_FLAGS.items():
            if message.startswith(f"GAConfig.{field} "):
                default = " (its default)" if given[field] is None else ""
                raise InvalidInputError(flag + message[len(f"GAConfig.{field}"):] + default) from None
        raise


#: Shortest time between two redraws of a progress bar (s): a generation takes a few ms, a redraw ~0.2 ms.
_PROGRESS_EVERY_S = 0.1


def _advance(bar, shown: list[float], n: int, last: bool, postfix) -> None:
    """Move ``bar`` to ``n``; redraw it, with the text ``postfix()``, if it was last drawn (``shown[0]``,
    ``time.monotonic``) at least :data:`_PROGRESS_EVERY_S` ago, or if this is the ``last`` update."""
    bar.n = n
    now = time.monotonic()
    if bar.disable or (now - shown[0] < _PROGRESS_EVERY_S and not last):
        return
    shown[0] = now
    bar.set_postfix_str(postfix(), refresh=False)
    bar.refresh()


def _drive(run, quiet: bool) -> int:
    """Run a record (a GA run or a map, :class:`hexlab.records.Record`) to the end with a progress bar on
    stderr; Ctrl-C saves and says how to resume."""
    from tqdm import tqdm

    start = run.progress()
    bar = tqdm(total=start.total, initial=start.done, unit=run.UNIT, file=sys.stderr, disable=quiet,
               dynamic_ncols=True, desc=run.VERB)
    shown = [-math.inf]

    def update(step):
        now = run.progress()

        def postfix():
            rate = (now.evaluations - start.evaluations) / max(now.elapsed_s - start.elapsed_s, 1e-9)
            best = "" if now.best is None else f"best {now.best:.2f} | "
            return best + (f"{now.note} | " if now.note else "") + f"{rate:,.0f} eval/s"

        _advance(bar, shown, now.done, now.finished, postfix)

    try:
        run.execute(update)
    except KeyboardInterrupt as err:
        bar.close()  # at the last finished step (bar.n)
        saved = run.saved_text()
        if saved is None:
            print(f"hexlab: interrupted before anything was saved; restart it with: {run.resume_hint()}",
                  file=sys.stderr)
        else:
            print(f"hexlab: interrupted; {saved} are saved in {run.run_dir}. Resume with: {run.resume_hint()}",
                  file=sys.stderr)
        return interrupt_exit_code(err)
    bar.close()
    end = run.progress()
    print(f"{run.run_dir}: {run.outcome_text()}; {end.elapsed_s:.1f} s, "
          f"{end.evaluations / max(end.elapsed_s, 1e-9):,.0f} evaluations/s")
    return 0


def _readings(args) -> dict:
    """``--readings PRESET`` overlaid with the readings among ``--param`` (validated)."""
    from hexlab.readings import resolve, split_readings

    return resolve(split_readings(dict(getattr(args, "param", [])))[0], args.readings)


def cmd_evolve(args) -> int:
    from hexlab.readings import split_readings
    from hexlab.runs import Run

    transfer = _transfer(args)
    run = Run.create(args.out, strategy=args.strategy, strategy_params=split_readings(dict(args.param))[1],
                     config=_ga_config(args), seed=args.seed, robot_file=args.robot,
                     checkpoint_every=args.checkpoint_every, command=["hexlab", *sys.argv[1:]], overwrite=args.force,
                     plugins=args.plugin, readings=_readings(args), transfer=transfer)
    if not args.quiet:
        how = f", transfer {transfer.method}" if transfer else ""
        print(f"run {args.out}: strategy {args.strategy}, seed {run.ga.seed}{how}", file=sys.stderr)
    return _drive(run, args.quiet)


def cmd_resume(args) -> int:
    from hexlab.runs import Run

    run = Run.open(args.run_dir, generations=args.generations, wall_time_s=args.wall_time, plugins=args.plugin)
    return _drive(run, args.quiet)


def cmd_show(args) -> int:
    """``hexlab show FOLDER``: a GA run or a map, by what its manifest says it is."""
    from hexlab.fitness import load_plugins
    from hexlab.illumination_record import FORMAT as MAP_FORMAT
    from hexlab.numerics import MODEL_VERSION
    from hexlab.records import record_format

    load_plugins(args.plugin)  # only what the user names: the record's plugin list is never imported
    if record_format(args.run_dir) == MAP_FORMAT:
        info, lines, states = _show_map(args)
    else:
        info, lines, states = _show_run(args)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from hexlab.gait import SERVO_NAMES

    lines.append(f"  reproduce: {info['reproduce']}")
    if info["model_version"] != MODEL_VERSION:
        lines.append(f"  model version {info['model_version']} (this hexlab computes model version {MODEL_VERSION}): "
                     f"shown as recorded; it cannot be resumed, and a rerun of its seed here gives other numbers")
    print("\n".join(lines))
    if states is not None:
        print(states[0])
        for label, row in zip(SERVO_NAMES, states[1]):
            print(f"    {label:<12} " + " ".join(f"{v:2d}" for v in row))
    return 0


def _show_run(args):
    """``(JSON summary, text lines, (title, best gait's states))`` of a GA run."""
    from hexlab.fitness import strategy_names
    from hexlab.runs import score_report, summarize_run

    info = summarize_run(args.run_dir)  # one snapshot: summary and best gait from the same checkpoint
    if info["best_states"] is None:
        raise HexlabError(f"{args.run_dir}: no generation saved yet; continue it with: hexlab resume {args.run_dir}")
    states = info["best_states"]
    info["best_components"] = None
    if info["strategy"] in strategy_names():
        info["best_components"] = score_report(_robot(args), states, [info["strategy"]],
                                               {info["strategy"]: info["strategy_params"]})[info["strategy"]]["components"]
    lines = [
        f"run {args.run_dir}: {info['status']} ({info['stop_reason']}), generation {info['generation']} "
        f"of {info['generations_budget']}, population {info['population_size']}, seed {info['seed']}",
        f"  strategy {info['strategy']}, robot {info['robot']}, {info['evaluations']} evaluations "
        f"in {info['elapsed_s'] or 0:.1f} s",
        f"  best fitness {info['best_fitness']:.4f} (generation {info['best_generation']}): {info['best_gait']}",
    ]
    if info.get("transfer"):
        used = {k: v for k, v in info["transfer"].items() if k != "method"}
        lines.append(f"  transfer {info['transfer']['method']}: the fitness is not the model's score alone "
                     f"({', '.join(f'{k} {v}' for k, v in used.items())})")
    if info["best_components"] is None:
        lines.append(f"  components: strategy {info['strategy']!r} is not registered (name its plugin with --plugin FILE)")
    else:
        lines.append("  components: " + ", ".join(f"{k} {v:.4g}" for k, v in info["best_components"].items()))
    return info, lines, ("  best gait (states; 4.5 deg * (s - 10)):", states)


def _show_map(args):
    """``(JSON summary, text lines, (title, best elite's states) or None)`` of a map."""
    from hexlab.illumination_record import summarize_illumination

    info = summarize_illumination(args.run_dir)
    d, c = info["descriptor"], info["config"]
    lines = [
        f"map {args.run_dir}: {info['status']}, {info['evaluations']} of {c['evaluations']} evaluations, "
        f"seed {info['seed']}",
        f"  descriptor {d['name']} ({', '.join(d['labels'])}), {d['cells']} cells; quality {c['quality']}; "
        f"robot {info['robot']}" + (f", damage {info['damage']}" if info["damage"] else ""),
        f"  filled {info['filled']} cells ({100 * info['coverage']:.1f}%), QD-score {info['qd_score']:.1f}, "
        f"{info['elapsed_s'] or 0:.1f} s",
    ]
    if info.get("transfer"):
        used = {k: v for k, v in info["transfer"].items() if k != "method"}
        lines.append(f"  transfer {info['transfer']['method']}: the quality is not the model's score alone "
                     f"({', '.join(f'{k} {v}' for k, v in used.items())})")
    best = info.get("best_elite")
    if not best:
        return info, lines, None
    measures = ", ".join(f"{k} {v:.3g}" for k, v in zip(d["labels"], best["measures"]))
    return info, lines, (f"  best elite: quality {best['objective']:.4f} in cell {best['cell']} ({measures})",
                         best["states"])


def cmd_score(args) -> int:
    from hexlab.fitness import load_plugins
    from hexlab.runs import score_report

    from hexlab.readings import split_readings

    load_plugins(args.plugin)
    gait = _gait_arg(args.gait)
    readings, params = _readings(args), split_readings(dict(args.param))[1]
    names = args.strategy or None
    if params and not names:
        raise InvalidInputError("--param with a strategy parameter needs --strategy (readings apply to all)")
    report = score_report(_robot(args), gait.states, names, {n: params for n in names or ()}, readings=readings)
    if args.json:
        print(json.dumps({"gait": gait.name or args.gait, "strategies": report}, indent=2))
        return 0
    print(f"gait {gait.name or args.gait}")
    for name, item in report.items():
        comps = ", ".join(f"{k} {v:.4g}" for k, v in item["components"].items())
        print(f"  {name:<10} {item['total']:9.4f}   {comps}")
    return 0


def _readings_option() -> dict:
    from hexlab.readings import PRESETS

    return dict(metavar="PRESET", choices=list(PRESETS),
                help=f"a named set of the paper's readings ({', '.join(PRESETS)}; default: hexlab's)")


def cmd_readings(args) -> int:
    from hexlab.readings import PRESETS, READINGS

    if args.json:
        print(json.dumps({"readings": {n: {"default": r.default, "kind": r.kind, "unit": r.unit,
                                             "choices": list(r.choices), "where": r.where, "quote": r.quote,
                                             "meaning": r.meaning, "why": r.why} for n, r in READINGS.items()},
                          "presets": {n: dict(p) for n, p in PRESETS.items()}}, indent=2))
        return 0
    for r in READINGS.values():
        print(f"{r.describe()}  [{r.kind}; {r.where}]")
        print(f"    paper: {r.quote}")
        print(f"    values: {r.meaning}")
        print(f"    why the default: {r.why}")
    for name, preset in PRESETS.items():
        print(f"preset {name}: " + (", ".join(f"{k}={v}" for k, v in preset.items()) or "the defaults"))
    return 0


def _add_evolution_commands(sub) -> None:
    plugin = dict(action="append", default=[], metavar="MODULE_OR_FILE",
                  help="import a module or .py file that registers fitness strategies (repeatable)")
    p = sub.add_parser("evolve", help="evolve a gait with the paper's GA and record the run")
    p.add_argument("--strategy", default="paper", help="fitness strategy (default paper; see `hexlab score`)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="KEY=VALUE",
                   help="strategy parameter or reading of the paper, e.g. --param target_mm=10000 "
                        "--param gene_order=position (repeatable; readings: `hexlab readings`)")
    p.add_argument("--readings", **_readings_option())
    p.add_argument("--generations", type=_nonnegative_int, help="generation budget (default 700)")
    p.add_argument("--population", type=_positive_int, help="population size (default 100)")
    p.add_argument("--mutants", type=_nonnegative_int, help="offspring mutated per generation (default 5)")
    p.add_argument("--genes-per-mutant", type=_nonnegative_int, help="genes changed per mutant (default 10)")
    p.add_argument("--crossover-rate", type=_finite_float, help="probability of crossover per offspring (default 1)")
    p.add_argument("--target-fitness", type=_finite_float, help="stop once the best fitness reaches this")
    p.add_argument("--stagnation", type=_positive_int, help="stop after this many generations without improvement")
    p.add_argument("--wall-time", type=_finite_float, metavar="SECONDS", help="stop after this much wall time")
    p.add_argument("--seed", type=_seed, help="run seed (default: drawn and recorded)")
    p.add_argument("--robot", metavar="TOML", help="robot geometry file (default: the CH3-R stand-in)")
    p.add_argument("--checkpoint-every", type=_positive_int, default=10, help="save every N generations (default 10)")
    _transfer_options(p)
    p.add_argument("--out", type=_path_arg, required=True, metavar="RUN_DIR", help="run folder to create")
    p.add_argument("--force", action="store_true", help="overwrite an existing run folder")
    p.add_argument("--plugin", **plugin)
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=cmd_evolve)

    p = sub.add_parser("resume", help="continue a recorded run from its last checkpoint")
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--generations", type=_nonnegative_int, help="new generation budget (default: the recorded one)")
    p.add_argument("--wall-time", type=_finite_float, metavar="SECONDS", help="new wall-time budget")
    p.add_argument("--plugin", **plugin)
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=cmd_resume)

    p = sub.add_parser("readings", help="list the paper's open readings: names, defaults, the paper's sentences, presets")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_readings)

    p = sub.add_parser("show", help="summarise a recorded run and print its best gait")
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--plugin", **plugin)
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("score", help="score a gait under every registered fitness strategy")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="KEY=VALUE",
                   help="reading (all strategies) or strategy parameter (with --strategy), repeatable")
    p.add_argument("--readings", **_readings_option())
    p.add_argument("gait", metavar="GAIT_FILE", help="a .csv/.json gait file, or preset:NAME")
    p.add_argument("--strategy", action="append", default=[], help="only these strategies (repeatable)")
    p.add_argument("--robot", metavar="TOML", help="robot geometry file (default: the CH3-R stand-in)")
    p.add_argument("--plugin", **plugin)
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_score)


# ---------------------------------------------------------------- real robot and physics (issue 7)


def cmd_export(args) -> int:
    from hexlab.ssc32 import commands_text, export_ssc32, send_ssc32, write_commands

    robot = _robot(args)
    gait = _gait_arg(args.gait)
    per = "increment" if args.increments else "position"
    time_ms = args.ms_per_increment if args.increments else args.ms_per_position
    commands = export_ssc32(robot, gait, time_ms=time_ms, cycles=args.cycles, per=per)
    if args.send and not args.port:
        raise HexlabError("--send needs --port PORT (e.g. /dev/ttyUSB0)")
    if args.out:
        size = write_commands(args.out, commands)
        print(f"wrote {len(commands)} SSC-32 group moves ({size} bytes) to {args.out}", file=sys.stderr)
    elif not args.send:
        sys.stdout.write(commands_text(commands).replace("\r\n", "\n"))
    if args.send:
        sent = send_ssc32(commands, args.port, baud=args.baud)
        print(f"sent {sent} group moves to {args.port} at {args.baud} baud", file=sys.stderr)
    elif args.port:
        print(f"dry run: add --send to write {len(commands)} group moves to {args.port}", file=sys.stderr)
    return 0


def cmd_physics(args) -> int:
    from hexlab.damage import damaged
    from hexlab.physics import compare_physics

    robot = damaged(_robot(args), args.damage) if args.damage else _robot(args)
    gait = _gait_arg(args.gait)
    result = compare_physics(robot, gait, cycles=args.cycles, settle_s=args.settle)
    report = {k: v for k, v in result.items() if k not in ("paths", "walk")}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"gait {report['gait']} on robot {robot.name}: {args.cycles} cycle(s), "
          f"{report['increments']} increments, {args.settle:g} s per increment in MuJoCo "
          f"({report['wall_time_s']:.2f} s wall)")
    print(f"  {'over the cycles':<26} {'model':>10} {'MuJoCo':>10}")
    rows = [("forward dy (mm)", "dy_mm"), ("sideways dx (mm, right +)", "dx_mm"), ("distance (mm)", "distance_mm"),
            ("heading change (deg)", "heading_change_deg"), ("mean height (mm)", "height_mean_mm"),
            ("height range (mm)", "height_range_mm"), ("stance-foot slip (mm)", "foot_slip_mm")]
    for label, key in rows:
        print(f"  {label:<26} {report['model'][key]:>10.1f} {report['physics'][key]:>10.1f}")
    if report["distance_ratio"] is not None:
        print(f"  MuJoCo / model distance {report['distance_ratio']:.2f}, directions {report['direction_error_deg']:.1f} "
              "deg apart")
    if report["physics"].get("fell"):
        print("  MuJoCo: the body touched the ground or tipped over")
    return 0


def _add_robot_commands(sub) -> None:
    robot = dict(metavar="TOML", help="robot file (default: the CH3-R stand-in, with its [ssc32] wiring)")
    p = sub.add_parser("export", help="export a gait for a real robot")
    target = p.add_subparsers(dest="target", metavar="TARGET", parser_class=_Parser)
    target.required = True
    e = target.add_parser("ssc32", help="Lynxmotion SSC-32 group moves (dry run unless --send)")
    e.add_argument("gait", metavar="GAIT_FILE", help="a .csv/.json gait file, or preset:NAME")
    e.add_argument("--out", type=_path_arg, metavar="FILE", help="write the commands here (default: print them)")
    e.add_argument("--ms-per-position", type=_positive_int, default=500, help="time of each group move (default 500)")
    e.add_argument("--increments", action="store_true",
                   help="one move per servo increment, the kinematic model's exact sequence")
    e.add_argument("--ms-per-increment", type=_positive_int, default=100, help="with --increments (default 100)")
    e.add_argument("--cycles", type=_positive_int, default=1, help="closed cycles after the lead-in (default 1)")
    e.add_argument("--robot", **robot)
    e.add_argument("--port", metavar="PORT", help="serial port of the SSC-32, e.g. /dev/ttyUSB0")
    e.add_argument("--baud", type=_positive_int, default=115200, help="serial baud rate (default 115200)")
    e.add_argument("--send", action="store_true", help="really send to --port (needs pyserial)")
    e.set_defaults(func=cmd_export)

    p = sub.add_parser("physics", help="walk a gait in MuJoCo and print it beside the kinematic model")
    p.add_argument("gait", metavar="GAIT_FILE", help="a .csv/.json gait file, or preset:NAME")
    p.add_argument("--cycles", type=_positive_int, default=3, help="closed cycles (default 3)")
    p.add_argument("--settle", type=_finite_float, default=0.1, metavar="SECONDS",
                   help="simulated time per servo increment (default 0.1)")
    p.add_argument("--robot", **robot)
    p.add_argument("--damage", metavar="SPEC", help="walk a damaged robot in both, e.g. leg_removed:FR")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_physics)


# ---------------------------------------------------------------- gait designer (issue 15)


def _pattern_arg(text: str):
    """A pattern name (tripod, ripple, wave) or six comma-separated lift transitions 0..8."""
    if "," not in text:
        return text
    try:
        return tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a pattern name or six integers 0..8 like 0,4,0,4,0,4, got {text!r}")


def cmd_design(args) -> int:
    from hexlab.designer import GaitDesign, design_gait, intended_motion
    from hexlab.gait import gait_to_csv, save_gait
    from hexlab.motion import simulate

    robot = _robot(args)
    design = GaitDesign(pattern=args.pattern, duty_factor=args.duty, stride_mm=args.stride, lift_mm=args.lift,
                        direction_deg=args.direction, turn_deg=args.turn, stance_mm=args.stance,
                        height_mm=args.height)
    made = design_gait(robot, design, name=args.name or "", snap=args.snap)
    want = intended_motion(design)
    got = {k: float(v[0]) for k, v in simulate(robot, made.gait).summary.to_dict().items()}
    report = {"design": design.to_dict(), "robot": robot.name, "snap": args.snap, "intended": want,
              "model": {k: got[k] for k in ("rho_mm", "direction_deg", "heading_change_deg", "steps",
                                             "height_mean_mm", "unstable_fraction")},
              "grid_foot_error_mm": {"max": made.max_foot_error_mm, "mean": made.mean_foot_error_mm},
              "out": args.out, "states": made.gait.states.tolist()}
    if args.out:
        save_gait(made.gait, args.out)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    if not args.out:
        sys.stdout.write(gait_to_csv(made.gait))
        return 0
    print(f"wrote {args.out}: {made.gait.name} on robot {robot.name}")
    print(f"  {'per cycle':<22} {'asked':>9} {'model':>9}")
    print(f"  {'distance (mm)':<22} {want['rho_mm']:>9.1f} {got['rho_mm']:>9.1f}")
    print(f"  {'direction (deg, left +)':<22} {want['direction_deg']:>+9.1f} {got['direction_deg']:>+9.1f}")
    print(f"  {'turn (deg, left +)':<22} {want['heading_change_deg']:>+9.1f} {got['heading_change_deg']:>+9.2f}")
    print(f"  steps per cycle {int(got['steps'])}; the 4.5 deg grid moves a foot by up to "
          f"{made.max_foot_error_mm:.1f} mm (mean {made.mean_foot_error_mm:.1f} mm, snap {args.snap})")
    return 0


def _add_design_command(sub) -> None:
    from hexlab.designer import DESIGN_DUTY

    p = sub.add_parser("design", help="design a gait from a few parameters (inverse kinematics, 4.5 deg grid)")
    p.add_argument("--pattern", type=_pattern_arg, default="tripod",
                   help="tripod, ripple, wave, or six lift transitions 0..8 for FR,MR,RR,FL,ML,RL (default tripod)")
    p.add_argument("--duty", type=_finite_float, default=DESIGN_DUTY,
                   help="share of the 9 transitions a foot is on the ground (default 4/9)")
    p.add_argument("--stride", type=_finite_float, default=60.0, metavar="MM", help="foot stroke on the ground (default 60)")
    p.add_argument("--lift", type=_finite_float, default=20.0, metavar="MM", help="foot lift in the air (default 20)")
    p.add_argument("--direction", type=_finite_float, default=0.0, metavar="DEG",
                   help="direction of travel from straight ahead, left + (default 0)")
    p.add_argument("--turn", type=_finite_float, default=0.0, metavar="DEG", help="heading change per cycle, left + (default 0)")
    p.add_argument("--stance", type=_finite_float, metavar="MM", help="foot distance from the body centre (default: neutral)")
    p.add_argument("--height", type=_finite_float, metavar="MM", help="body height, eq. 12 (default: neutral)")
    p.add_argument("--snap", choices=("nearest", "round"), default="nearest",
                   help="grid snapping: nearest foot (default) or each servo rounded")
    p.add_argument("--name", help="gait name (default from the parameters)")
    p.add_argument("--robot", metavar="TOML", help="robot geometry file (default: the CH3-R stand-in)")
    p.add_argument("--out", type=_path_arg, metavar="GAIT_FILE",
                   help="write the gait here (.csv or .json); default: print CSV")
    p.add_argument("--json", action="store_true", help="print a JSON report instead of text")
    p.set_defaults(func=cmd_design)


# ---------------------------------------------------------------- studies (issue 6)


def cmd_sweep(args) -> int:
    from hexlab.study import StudySpec, parse_seeds, parse_setting, progress_line, run_study

    strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
    spec = StudySpec.build(strategies, parse_seeds(args.seeds), generations=args.generations,
                           settings=[parse_setting(s) for s in args.set], checkpoint_every=args.checkpoint_every,
                           plugins=args.plugin, robot_file=args.robot, preset=args.readings)
    total = len(spec.runs())
    workers = args.workers or os.cpu_count() or 1
    where = f"Dask scheduler {args.scheduler}" if args.scheduler else f"{min(workers, total)} local worker process(es)"
    if not args.quiet:
        print(f"sweep {args.out}: {total} runs ({len(strategies)} strategies x {len(spec.seeds)} seeds"
              f"{' x settings' if spec.axes else ''}) on {where}", file=sys.stderr)

    def report(outcome, done, n):
        if not args.quiet:
            print(progress_line(outcome, done, n), file=sys.stderr, flush=True)

    try:
        result = run_study(args.out, spec, workers=args.workers, scheduler=args.scheduler, on_outcome=report)
    except KeyboardInterrupt as err:
        print(f"hexlab: interrupted; finished runs and checkpoints are kept in {args.out}. "
              f"Run the same command again to continue.", file=sys.stderr)
        return interrupt_exit_code(err)
    print(f"{args.out}: {total} runs ({result.count('created')} new, {result.count('resumed')} resumed, "
          f"{result.count('skipped')} already finished) in {result.wall_time_s:.1f} s; "
          f"tables runs.parquet, generations.parquet")
    return 0


def cmd_report(args) -> int:
    from hexlab.fitness import load_plugins
    from hexlab.report import write_report

    load_plugins(args.plugin)  # only what the user names: study.json's plugin list is never imported
    out = write_report(args.study_dir, args.out, target=args.target, markdown=args.markdown)
    print(f"wrote {out}" + (f" and {args.markdown}" if args.markdown else ""))
    return 0


def _add_study_commands(sub) -> None:
    p = sub.add_parser("sweep", help="run a grid of GA runs (strategies x seeds x settings) into a study folder")
    p.add_argument("--strategies", default="distance,target,bounded,paper",
                   help="comma-separated fitness strategies (default: the paper's four)")
    p.add_argument("--seeds", default="1-10", help="seeds, e.g. 1-10 or 1,3,5-7; the same for every strategy")
    p.add_argument("--generations", type=_nonnegative_int, help="generation budget of every run (default 700)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=V1[,V2...]",
                   help="GA setting, strategy parameter or reading, a grid axis if several values: "
                        "population_size=50, paper.target_weight=0.5,0.75, target_mm=1000,10000, "
                        "motion_rule=paper,rigid (repeatable)")
    p.add_argument("--readings", **_readings_option())
    p.add_argument("--out", type=_path_arg, required=True, metavar="STUDY_DIR", help="study folder (re-run to resume)")
    p.add_argument("--workers", type=_positive_int, help="local worker processes (default: all CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler, e.g. tcp://10.0.0.5:8786")
    p.add_argument("--checkpoint-every", type=_positive_int, default=10, help="save runs every N generations")
    p.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE",
                   help="import a module or .py file that registers fitness strategies (repeatable)")
    p.add_argument("--robot", metavar="TOML", help="robot geometry file for every run (default: the CH3-R stand-in)")
    p.add_argument("--quiet", action="store_true", help="no per-run progress lines")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("report", help="write a self-contained HTML report of a study")
    p.add_argument("study_dir", metavar="STUDY_DIR")
    p.add_argument("--out", type=_path_arg, metavar="HTML", help="report file (default STUDY_DIR/report.html)")
    p.add_argument("--target", type=_finite_float, default=61.06,
                   help="fitness target for generations-to-target (default 61.06, the paper's best)")
    p.add_argument("--markdown", type=_path_arg, metavar="MD", help="also write a markdown summary table here")
    p.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE",
                   help="import the module or .py file that registers a study's plug-in strategy (repeatable)")
    p.set_defaults(func=cmd_report)


# ---------------------------------------------------------------- classroom lessons (issue 14)


def _lesson_selection(only: str | None):
    from hexlab.lessons import find_lessons

    lessons = find_lessons()
    if not only:
        return lessons
    chosen = []
    for item in (s.strip() for s in only.split(",") if s.strip()):
        match = [p for p in lessons if p.stem == item or p.stem.split("_", 1)[0] == item.zfill(2)]
        if not match:
            close = difflib.get_close_matches(item, [p.stem for p in lessons], n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise HexlabError(f"no lesson {item!r}{hint} (lessons: {', '.join(p.stem for p in lessons)})")
        chosen += [p for p in match if p not in chosen]
    return chosen


def cmd_lessons(args) -> int:
    from hexlab.lessons import export_html, parameter_names, read_lesson

    lessons = _lesson_selection(args.only)
    if not args.html:
        for path in lessons:
            nb = read_lesson(path)
            title = next((c.source.splitlines()[0].lstrip("# ").strip() for c in nb.cells
                          if c.cell_type == "markdown" and c.source.startswith("#")), "")
            print(f"{path.stem:<26} {title}   (parameters: {', '.join(parameter_names(nb)) or 'none'})")
        return 0
    params = dict(args.param)
    named = {p: parameter_names(read_lesson(p)) for p in lessons}
    unused = [k for k in params if not any(k in names for names in named.values())]
    if unused:
        raise HexlabError(f"--param {unused[0]}: no chosen lesson has that parameter")
    for path in lessons:
        mine = {k: v for k, v in params.items() if k in named[path]}
        print(f"lessons: running {path.name}" + (f" with {mine}" if mine else "") + " ...", file=sys.stderr, flush=True)
        start = time.perf_counter()
        out = export_html(path, args.html, parameters=mine, timeout_s=args.timeout)
        print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - start:.0f} s)", flush=True)
    return 0


def _add_lesson_commands(sub) -> None:
    p = sub.add_parser("lessons", help="list the classroom lessons, or run them into offline HTML pages")
    p.add_argument("--html", type=_path_arg, metavar="DIR",
                   help="run each lesson and write DIR/NN_name.html: one self-contained "
                        "page with its figures, equations and 3-D views (works offline)")
    p.add_argument("--only", metavar="NN[,NN...]", help="only these lessons, by number or name (e.g. 01,03)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="set a lesson parameter (its parameters cell), e.g. GENERATIONS=20 (repeatable)")
    p.add_argument("--timeout", type=_positive_float, default=600, metavar="SECONDS",
                   help="limit per cell (default 600)")
    p.set_defaults(func=cmd_lessons)


# ---------------------------------------------------------------- illumination and damage recovery (issue 13)


def _illumination_config(args):
    from hexlab.illumination import IlluminationConfig

    changes = {"descriptor": args.descriptor, "quality": args.quality, "quality_params": dict(args.param),
               "evaluations": args.evaluations, "batch_size": args.batch_size,
               "genes_per_child": args.genes_per_child, "cvt_cells": args.cvt_cells}
    return IlluminationConfig(**{k: v for k, v in changes.items() if v is not None})


def cmd_illuminate(args) -> int:
    from hexlab.illumination_record import IlluminationRun

    if args.resume:
        fixed = [flag for flag in ("--descriptor", "--quality", "--param", "--batch-size", "--genes-per-child",
                                   "--cvt-cells", "--seed", "--robot", "--damage", "--checkpoint-every", "--out",
                                   "--force", "--transfer", "--transfer-param")
                 if getattr(args, flag[2:].replace("-", "_")) not in (None, [], False)]
        if fixed:  # they were silently ignored: a map continues as it was recorded
            raise HexlabError(f"illuminate --resume continues the map as it was recorded: {fixed[0]} cannot change "
                              f"it (only --evaluations can); leave it out, or start a new map with --out")
        run = IlluminationRun.open(args.resume, evaluations=args.evaluations)
    else:
        if not args.out:
            raise HexlabError("illuminate: give --out MAP_DIR for a new map, or --resume MAP_DIR")
        run = IlluminationRun.create(args.out, _illumination_config(args), seed=args.seed, robot_file=args.robot,
                                     damage=args.damage, checkpoint_every=args.checkpoint_every or 10,
                                     command=["hexlab", *sys.argv[1:]], overwrite=args.force, transfer=_transfer(args))
    ill = run.illumination
    if not args.quiet:
        how = f", transfer {ill.transfer.config.method}" if ill.transfer is not None else ""
        print(f"map {run.run_dir}: {ill.descriptor.name} ({ill.cells} cells), quality {ill.config.quality}, "
              f"seed {ill.seed}{how}", file=sys.stderr)
    return _drive(run, args.quiet)


def cmd_adapt(args) -> int:
    from hexlab.adapt import AdaptConfig, adapt_steps
    from hexlab.damage import damaged
    from hexlab.gait import Gait, save_gait
    from hexlab.illumination_record import load_map

    manifest, elites, intact = load_map(args.map_dir)  # checked, every elite re-scored on the map's robot
    if manifest["robot"].get("damage"):
        raise HexlabError(f"{args.map_dir} was illuminated on a damaged robot ({manifest['robot']['damage']}); "
                          "adapt starts from a map of the intact robot")
    if args.robot and _robot(args).to_dict() != intact.to_dict():  # finding 9: it used to adapt another robot
        raise HexlabError(f"--robot {args.robot} is not the robot {args.map_dir} was illuminated on "
                          f"({intact.name}, recorded in its manifest.json); leave --robot out to use the map's")
    robot = damaged(intact, args.damage)
    if robot.to_dict().get("damage") is None:
        raise HexlabError("adapt: --damage names no damage; give e.g. --damage leg_removed:FR")
    config = AdaptConfig(kappa=args.kappa, rho=args.rho, alpha=args.alpha, max_trials=args.max_trials,
                         trials=args.trials, physics_cycles=args.physics_cycles)
    quality, params = manifest["config"]["quality"], manifest["config"]["quality_params"]
    trials = []
    for trial in adapt_steps(elites, manifest["descriptor"]["ranges"], robot, quality, params, config):
        trials.append(trial)
        if not args.json:
            print(f"trial {trial.trial:2d}: cell {trial.cell:5d}  map {trial.prior:8.3f}  predicted "
                  f"{trial.predicted:8.3f}  observed {trial.observed:8.3f}  best {trial.best:8.3f}  "
                  f"(stop at {args.alpha:.2f} x {trial.max_predicted:.3f})")
    best = max(trials, key=lambda t: (t.observed, -t.trial))
    report = {"map": str(args.map_dir), "damage": args.damage, "quality": quality, "trials_in": args.trials,
              "trials": [vars(t) for t in trials],
              "first_observed": trials[0].observed, "best_observed": best.observed, "best_trial": best.trial,
              "best_states": elites.states[best.row].tolist()}
    if args.out:
        save_gait(Gait(elites.states[best.row], name=f"adapted to {args.damage} (trial {best.trial})"), args.out)
        report["gait_file"] = str(args.out)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    cycles = f"{args.physics_cycles} cycle{'s' if args.physics_cycles != 1 else ''}"
    where = "the kinematic model" if args.trials == "model" else f"MuJoCo ({cycles} each)"
    print(f"{args.damage}: {len(trials)} trial(s) in {where}; the intact best gait scores {trials[0].observed:.3f} on the "
          f"damaged robot, the recovered gait (trial {best.trial}) {best.observed:.3f}"
          + (f"; saved to {args.out}" if args.out else ""))
    return 0


def _add_illumination_commands(sub) -> None:
    p = sub.add_parser("illuminate", help="MAP-Elites: the best gait for every kind of behaviour (a map)")
    p.add_argument("--descriptor", help="behaviour space: travel (direction x heading change) or duty (default travel)")
    p.add_argument("--quality", help="a fitness strategy, or rho (mm per cycle) (default paper)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="KEY=VALUE",
                   help="quality strategy parameter (repeatable)")
    p.add_argument("--evaluations", type=_positive_int, help="evaluation budget (default 20000)")
    p.add_argument("--batch-size", type=_positive_int, help="gaits per iteration (default 100)")
    p.add_argument("--genes-per-child", type=_positive_int, help="genes each mutation changes (default 10)")
    p.add_argument("--cvt-cells", type=_positive_int, help="cells of the duty CVT archive (default 1000)")
    p.add_argument("--seed", type=_seed, help="run seed (default: drawn and recorded)")
    p.add_argument("--robot", metavar="TOML", help="robot geometry file (default: the CH3-R stand-in)")
    p.add_argument("--damage", metavar="SPEC", help="illuminate a damaged robot, e.g. leg_removed:FR")
    p.add_argument("--checkpoint-every", type=_positive_int, help="save every N iterations (default 10)")
    _transfer_options(p)
    p.add_argument("--out", type=_path_arg, metavar="MAP_DIR", help="record folder to create")
    p.add_argument("--resume", type=_path_arg, metavar="MAP_DIR",
                   help="continue a recorded map (optionally with --evaluations)")
    p.add_argument("--force", action="store_true", help="overwrite an existing record folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=cmd_illuminate)

    p = sub.add_parser("adapt", help="recover from damage: Intelligent Trial and Error over a map")
    p.add_argument("map_dir", metavar="MAP_DIR", help="a map recorded by `hexlab illuminate`")
    p.add_argument("--damage", required=True, metavar="SPEC",
                   help="leg_removed:LEG, short_tibia:LEG:FRACTION or stuck:LEG_JOINT:STATE (join with +)")
    p.add_argument("--robot", metavar="TOML",
                   help="the map's robot as a file, checked against the map (default: the robot the map records)")
    p.add_argument("--kappa", type=_finite_float, default=0.05, help="UCB exploration weight (default 0.05)")
    p.add_argument("--rho", type=_finite_float, default=0.4, help="GP length scale, range-scaled units (default 0.4)")
    p.add_argument("--alpha", type=_finite_float, default=0.9, help="stop at this share of the best prediction (default 0.9)")
    p.add_argument("--max-trials", type=_positive_int, default=20, help="trials at most (default 20)")
    p.add_argument("--trials", choices=("model", "physics"), default="model",
                   help="walk each trial in the kinematic model or in MuJoCo (hexlab[physics]) (default model)")
    p.add_argument("--physics-cycles", type=_positive_int, default=1,
                   help="MuJoCo trials: cycles after the lead-in, the last scored (default 1)")
    p.add_argument("--out", type=_path_arg, metavar="GAIT_FILE", help="save the recovered gait (.json or .csv)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_adapt)


class Signalled(KeyboardInterrupt):
    """SIGTERM or SIGHUP, handled like Ctrl-C (runs save and say how to resume); exit 128 + signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _signalled(signum, frame):
    raise Signalled(signum)


def interrupt_exit_code(err: BaseException) -> int:
    """128 + the signal that interrupted: 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP."""
    return 128 + int(getattr(err, "signum", signal.SIGINT))


def _one_line(message: str) -> str:
    from hexlab.fileio import printable

    return printable(message, 2000)


def main(argv: list[str] | None = None) -> int:
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            if hasattr(signal, name):
                previous[name] = signal.signal(getattr(signal, name), _signalled)
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except HexlabError as err:
        if getattr(err, "usage", ""):
            print(err.usage, file=sys.stderr)
        print(f"hexlab: error: {_one_line(str(err))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        print("hexlab: interrupted", file=sys.stderr)
        return interrupt_exit_code(err)
    except BrokenPipeError:
        return 0
    except OSError as err:  # an environment failure hexlab did not wrap: still one line, no traceback
        print(f"hexlab: error: {_one_line(str(err))}", file=sys.stderr)
        return 2
    finally:
        if argv is None and threading.current_thread() is threading.main_thread():
            # the command is over and its record saved: from here a Ctrl-C just ends the process (as a
            # shell's does), instead of raising KeyboardInterrupt in an exit handler with a traceback
            signal.signal(signal.SIGINT, signal.SIG_DFL)
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)


def run() -> None:
    """The ``hexlab`` command: :func:`main`, then the process ends without tearing the interpreter down.

    A normal exit frees every object and module one by one. After numba has loaded
    its kernels that takes as long as 35 generations of a run: ``hexlab evolve
    --generations 1`` took 0.90 s with it and 0.75 s without (docs/benchmarks.md,
    sixth round). So once the command is over, its records written and closed, the
    exit handlers are run (``atexit``: a plugin's, and ``weakref.finalize`` ones such
    as temporary folders), the standard streams flushed, and the process ends with
    ``os._exit``. While another thread that the interpreter would wait for is alive
    (a server's), or without the handlers' runner, it exits the normal way.
    """
    code = main()
    others = [t for t in threading.enumerate() if t is not threading.current_thread() and not t.daemon]
    run_handlers = getattr(atexit, "_run_exitfuncs", None)
    if others or run_handlers is None:
        sys.exit(code)
    run_handlers()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:  # a reader that went away, as main() treats it
        pass
    except OSError:
        code = code or 1
    os._exit(code)


if __name__ == "__main__":
    run()
