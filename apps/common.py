"""Session-state helpers shared by the app's pages (no model code here).

Everything a user changes lives in ``st.session_state`` (one per browser
session); this module holds no mutable state of its own. Model work is done by
public ``hexlab`` calls; this file only wires them to Streamlit.

Session keys:

=================  ===========================================================
key                value
=================  ===========================================================
``pose_deg``       ``(6, 3)`` list of servo angles (deg) shown on the Pose page
``gait``           the :class:`hexlab.Gait` open on the Gait page
``gait_version``   int, bumped whenever ``gait`` is replaced (resets the editor)
``gait_undo``      list of earlier :class:`hexlab.Gait` (newest last), for the Gait page's Undo
``lut_base``       ``(gait_version, DataFrame)``: the grid editor's data, fixed while the version holds
``grid_notice``    ``(kind, message)`` shown once above the grid editor, or absent
``gait_notice``    ``(kind, message)`` shown once on the Gait page, or absent
``physics_result`` ``{"key", "result", "wall_s"}``: the Gait page's last MuJoCo cross-check
                   (``key`` is the gait's states and cycles it was run for)
``evolve_job``     the Evolve page's :class:`EvolutionJob`, or absent
``compare_jobs``   list of the Compare page's :class:`EvolutionJob`
``robot``          the :class:`hexlab.Robot` chosen on the Robot page (absent: the default)
``robot_version``  int, bumped whenever ``robot`` changes
``designed``       the Design page's last :class:`hexlab.designer.DesignedGait`, or absent
=================  ===========================================================
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import itertools
import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import streamlit as st

import hexlab
from hexlab.evolution import GAConfig, GenerationStats
from hexlab.fileio import acquire_lock, printable, release_lock
from hexlab.runs import archive_run, list_runs, read_record

import prepare

#: Folder for run records written by the app (override with HEXLAB_RUNS_DIR).
RUNS_ENV = "HEXLAB_RUNS_DIR"
#: Smallest population the GA accepts with its default 5 mutants (the widgets' minimum).
MIN_POPULATION = GAConfig().mutants
#: The GA is advanced in slices of about this long between screen updates (s).
UPDATE_EVERY_S = 0.25


# ------------------------------------------------------------------ start-up


# ------------------------------------------------------------------ a class server's door

#: Set by ``hexlab app --class N`` (apps/serve.py): the join token the teacher hands out, and the session cap.
TOKEN_ENV, CLASS_SIZE_ENV = "HEXLAB_CLASS_TOKEN", "HEXLAB_CLASS_SIZE"
_ADMITTED: set[str] = set()  # the sessions let in (their ids), server-wide
_ADMITTED_LOCK = threading.Lock()


def _live_sessions() -> set[str] | None:
    """Ids of the sessions connected now (None if the runtime cannot say: then every admitted one counts)."""
    try:
        from streamlit.runtime import Runtime

        return {info.session.id for info in Runtime.instance()._session_mgr.list_active_sessions()}
    except Exception:  # noqa: BLE001 -- Streamlit's session manager is not public API; counting all is safe
        return None


def admit() -> None:
    """On a class server: no join token in the page's address (``?join=...``), no page; at most the
    class's size of sessions at once (a closed tab frees its place). Elsewhere nothing happens."""
    import hmac

    token = os.environ.get(TOKEN_ENV)
    ss = st.session_state
    if not token or ss.get("admitted"):
        return
    if not hmac.compare_digest(str(st.query_params.get("join", "")).encode(), token.encode()):
        st.title("hexlab")
        st.info("This is a class's server: open the join link your teacher gives you (it ends in ?join=...).")
        st.stop()
    from streamlit.runtime.scriptrunner import get_script_run_ctx

    me = get_script_run_ctx().session_id
    size = int(os.environ.get(CLASS_SIZE_ENV) or 0)
    with _ADMITTED_LOCK:
        live = _live_sessions()
        if live is not None:
            _ADMITTED.intersection_update(live)  # closed tabs give their places back
        if size and len(_ADMITTED) >= size and me not in _ADMITTED:
            st.title("hexlab")
            st.warning(f"The class is full: {size} sessions are open. Close a tab you no longer use, or ask "
                       "your teacher.")
            st.stop()
        _ADMITTED.add(me)
    ss["admitted"] = True


def _console(line: str) -> None:
    print(f"hexlab app: {line}", file=sys.stderr, flush=True)


@st.cache_resource(show_spinner=False)
def _preparing() -> threading.Thread:
    """Once per server: :func:`prepare.prepare` in a thread (``hexlab app`` has usually started it already:
    then this thread just waits for it), and after it the evolution worker process."""

    def run() -> None:
        prepare.prepare(_console)
        _WORKER.warm()  # the evolution worker loads its kernels beside the server (a first Start waits for it)

    thread = threading.Thread(target=run, name="hexlab-prepare", daemon=True)
    thread.start()
    return thread


def warm_up() -> None:
    """Make sure the model is ready before a page draws: a progress bar while :func:`prepare.prepare` runs.

    numba loads (or, with a stale cache, compiles) each kernel on first use; doing it once per server,
    as the server starts, keeps the first slider move or Start press as fast as the later ones.
    """
    _preparing()
    progress = prepare.PROGRESS
    bar = st.empty()  # on every run, so that the page's elements keep their places (a moved 3-D view reloads)
    while not progress.done:
        doing = f"compiling {progress.compiling.rsplit('.', 1)[-1]}, " if progress.compiling else ""
        bar.progress(progress.step / progress.total,
                     text=f"Preparing the model, once per server start: {doing}{progress.label or 'starting'} "
                          f"({progress.step + 1} of {progress.total}, "
                          f"{time.monotonic() - progress.started if progress.started else 0:.0f} s)")
        time.sleep(0.2)
    bar.empty()
    if progress.error:
        st.error(f"The model could not be prepared: {progress.error}")


# ------------------------------------------------------------------ robot and gait


def robot() -> hexlab.Robot:
    """The robot every page uses: the one chosen on the Robot page, else hexlab's default (frozen)."""
    return st.session_state.get("robot") or hexlab.default_robot()


def set_robot(new: hexlab.Robot | None) -> None:
    """Use ``new`` on every page (``None``: back to the default); the Pose page's pose is reset."""
    ss = st.session_state
    if new is None:
        ss.pop("robot", None)
    else:
        ss["robot"] = new
    ss["robot_version"] = ss.get("robot_version", 0) + 1
    # poses, body-pose sliders and the designer's stance were set for the old robot's geometry
    for key in [k for k in ss if str(k).startswith(("pose_", "body_")) or k in ("design_stance", "design_height")]:
        del ss[key]


def robot_key(r: hexlab.Robot) -> str:
    """A cache key for a robot's geometry (and its damage, for a damaged robot of the Adapt page)."""
    damage = getattr(r, "damage", None)
    return json.dumps(r.to_dict(), sort_keys=True) + ("" if damage is None else f"|{damage!r}")


# ------------------------------------------------------------------ walks, cached by the gait's bytes
# A rerun (any click) runs the page again; what it draws from a gait is looked up by the gait's bytes,
# so a rerun that did not change the gait neither walks it again nor builds its 3-D view again, and
# the view's message is the same bytes (Streamlit then sends a reference, not the ~180 kB again).
# Shared by every session (read-only objects); the least recently used are dropped first.


def gait_bytes(gait) -> bytes:
    """The gait's states as bytes (the cache key of everything drawn from it)."""
    states = gait.states if isinstance(gait, hexlab.Gait) else gait
    return np.ascontiguousarray(states, dtype=np.int16).tobytes()


@st.cache_resource(max_entries=256, show_spinner=False)
def _simulation(key: str, states: bytes, cycles: int, _robot: hexlab.Robot) -> hexlab.Simulation:
    lut = np.frombuffer(states, dtype=np.int16).reshape(18, 9).astype(np.int64)
    return hexlab.simulate(_robot, hexlab.Gait(lut), cycles=cycles)


def simulation(robot: hexlab.Robot, gait, cycles: int) -> hexlab.Simulation:
    """``hexlab.simulate(robot, gait, cycles)``, once per robot, gait and cycles (do not modify the result)."""
    return _simulation(robot_key(robot), gait_bytes(gait), int(cycles), robot)


@st.cache_resource(max_entries=128, show_spinner=False)
def _walk(key: str, states: bytes, cycles: int, _robot: hexlab.Robot) -> dict:
    from hexlab.viz import trajectory_scene

    return trajectory_scene(_simulation(key, states, cycles, _robot).trajectory, fps=20)


def walk(robot: hexlab.Robot, gait, cycles: int) -> dict:
    """The 3-D walk of ``gait`` (``hexlab.viz.trajectory_scene``) for :func:`viewer_component.walk_viewer`."""
    return _walk(robot_key(robot), gait_bytes(gait), int(cycles), robot)


def current_gait() -> hexlab.Gait:
    ss = st.session_state
    if "gait" not in ss:
        ss["gait"] = hexlab.load_preset("tripod")
        ss["gait_version"] = 0
    return ss["gait"]


# ------------------------------------------------------------------ the page's address keeps the gait and robot
# A reload (or a bookmark) starts a new session: the session's gait and robot are written into the address
# (?gait=...&robot=...) on every run and read back, checked, when a session starts. They are data: the gait
# is 162 characters, one state each; the robot its file's fields, checked by hexlab's robot loader.

_STATE_CHARS = "0123456789abcdefghijklmnopqrstuvwxyz"  # a state per character (0..35)
_URL_NAME_CHARS = 60
_URL_ROBOT_BYTES = 4096


def gait_to_url(gait: hexlab.Gait) -> str | None:
    states = np.asarray(gait.states).ravel()
    if states.min() < 0 or states.max() >= len(_STATE_CHARS):
        return None
    return "".join(_STATE_CHARS[int(s)] for s in states)


def gait_from_url(text: str, name: str = "") -> hexlab.Gait:
    """A gait from the address; HexlabError saying what is wrong (the gait is checked as any gait file is)."""
    if len(text) != 18 * 9 or any(c not in _STATE_CHARS for c in text):
        raise hexlab.InvalidInputError(f"the address's gait must be {18 * 9} characters 0-9, a-z, got {len(text)}")
    states = np.array([_STATE_CHARS.index(c) for c in text]).reshape(18, 9)
    return hexlab.Gait(states, name=printable(name, _URL_NAME_CHARS))


def robot_to_url(r: hexlab.Robot) -> str:
    import base64

    doc = json.dumps(r.to_dict(), separators=(",", ":"), sort_keys=True).encode()
    return base64.urlsafe_b64encode(doc).decode().rstrip("=")


def robot_from_url(text: str) -> hexlab.Robot:
    import base64
    import binascii

    from hexlab.robot import robot_from_dict

    if len(text) > _URL_ROBOT_BYTES:
        raise hexlab.InvalidInputError(f"the address's robot is over {_URL_ROBOT_BYTES} characters")
    try:
        doc = json.loads(base64.urlsafe_b64decode(text + "=" * (-len(text) % 4)))
    except (binascii.Error, ValueError) as err:
        raise hexlab.InvalidInputError(f"the address's robot is not readable ({type(err).__name__})") from None
    if not isinstance(doc, dict):
        raise hexlab.InvalidInputError("the address's robot is not a robot file's table")
    return robot_from_dict(doc, source="the page's address")


def url_state() -> None:
    """Read the gait and robot from the address when a session starts; write them into it on every run."""
    ss, params = st.session_state, st.query_params
    if "url_read" not in ss:
        ss["url_read"] = True
        if "robot" in params:
            try:
                set_robot(robot_from_url(params["robot"]))
            except hexlab.HexlabError as err:
                st.warning(f"The robot in the page's address was not used: {user_error(err)}")
        if "gait" in params:
            try:
                set_gait(gait_from_url(params["gait"], params.get("gait_name", "")), undoable=False)
            except hexlab.HexlabError as err:
                st.warning(f"The gait in the page's address was not used: {user_error(err)}")
    want = {}
    if "gait" in ss and (text := gait_to_url(ss["gait"])) is not None:
        want["gait"] = text
        if ss["gait"].name:
            want["gait_name"] = printable(ss["gait"].name, _URL_NAME_CHARS)
    if ss.get("robot") is not None:
        want["robot"] = robot_to_url(ss["robot"])
    for key in ("gait", "gait_name", "robot"):
        if key in want and params.get(key) != want[key]:
            params[key] = want[key]
        elif key not in want and key in params:
            del params[key]


#: Gaits kept for Undo (each change pushes the gait it replaces).
UNDO_DEPTH = 100


def remember(gait: hexlab.Gait) -> None:
    """Push ``gait`` (about to be replaced) onto the Undo history."""
    history = st.session_state.setdefault("gait_undo", [])
    history.append(gait)
    del history[:-UNDO_DEPTH]


def set_gait(gait: hexlab.Gait, notice: str | None = None, *, undoable: bool = True, where: str = "top") -> None:
    """Replace the session's gait (and reset the grid editor, whose edits are relative to it).

    ``notice``: a success message shown on the Gait page at ``where`` (see :func:`notify`).
    """
    ss = st.session_state
    if undoable and "gait" in ss and ss["gait"] != gait:
        remember(ss["gait"])
    ss["gait"] = gait
    ss["gait_version"] = ss.get("gait_version", 0) + 1
    if notice:
        notify("success", notice, where=where)


def undo_gait() -> bool:
    """Go back to the gait before the last change; False if there is nothing to undo."""
    history = st.session_state.get("gait_undo", [])
    if not history:
        return False
    set_gait(history.pop(), undoable=False)
    return True


def notify(kind: str, message: str, *, where: str = "top") -> None:
    """Queue a message (``"success"``, ``"error"``, ``"info"``) for the next Gait page render.

    ``where`` names the spot it is shown at, next to what caused it: ``"top"`` (another page opened
    a gait here), ``"load"`` (under the preset, run and upload controls), ``"edit"`` (under the
    edit buttons).
    """
    st.session_state["gait_notice"] = (kind, message, where)


def show_notice(where: str = "top") -> None:
    """Show (once) the queued notice if it belongs at ``where``."""
    notice = st.session_state.get("gait_notice")
    if notice and notice[2] == where:
        del st.session_state["gait_notice"]
        getattr(st, notice[0])(notice[1])


#: An absolute path's folders (a path starts after a space, quote or bracket, not inside a word or URL).
_ABSOLUTE_DIRS = re.compile(r"(?<![\w.~/:])/(?:[^\s/'\"`:,;()\[\]]+/)+")


def user_error(err: BaseException | str) -> str:
    """An error as one line for a page: no traceback and no server path.

    Paths under the runs folder are shown from the runs folder's name on (``runs/RUN/checkpoint.json``);
    any other absolute path keeps only its last part.
    """
    message = str(err)
    root = runs_dir()
    for prefix in sorted({str(root.resolve()), str(root.absolute())}, key=len, reverse=True):
        message = message.replace(prefix, root.name)
    return text(_ABSOLUTE_DIRS.sub("", message), 300)


#: Characters that start Markdown, HTML or a Streamlit directive anywhere in a line.
_MARKUP = re.compile(r"[\\`*$~&<\[\]]")
#: An underscore that could open or close emphasis (one inside a word, as in ``FR_pelvis``, cannot).
_EMPHASIS = re.compile(r"(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])")
#: A colon that starts ``:emoji:``, ``:red[...]``, ``:material/icon:`` or ends a scheme (``http:``).
_DIRECTIVE = re.compile(r":(?=[A-Za-z/])")
#: Marks that make a heading, a quote or a list at the start of a line.
_LINE_START = re.compile(r"^([#>+=-]|\d+(?=[.)]))")


def text(value, max_len: int = 300) -> str:
    """``value`` (a name, a file name, a message that holds one) as literal text in Streamlit's Markdown.

    Captions, notices, headers, labels and help texts render Markdown, so a gait named
    ``![](http://host/x.png)`` made the page fetch that image and ``[x](javascript:...)`` was a
    link. Here each character that could start an image, a link, HTML, a code span, emphasis,
    math, a Streamlit directive or an autolink gets a backslash (Markdown then shows the
    character itself), as does a heading or list mark at the start; the text is one printable
    line (:func:`hexlab.fileio.printable`). Plain-text widgets (select boxes, tables) take names as
    they are.
    """
    value = printable(str(value), max_len)
    value = _MARKUP.sub(lambda m: "\\" + m.group(), value)
    value = _EMPHASIS.sub(r"\\_", value)
    value = _DIRECTIVE.sub(r"\\:", value)
    value = re.sub(r"(?i)\b(www)\.", r"\1\\.", value)
    return _LINE_START.sub(lambda m: m.group() + "\\" if m.group()[0].isdigit() else "\\" + m.group(), value)


# ------------------------------------------------------------------ run records


def runs_dir() -> Path:
    return Path(os.environ.get(RUNS_ENV, "runs"))


def saved_runs() -> dict[str, Path]:
    """Run records under :func:`runs_dir` (:func:`hexlab.runs.list_runs`), newest first: label -> folder.

    Unreadable records are skipped; :func:`skipped_runs` says which and why.
    """
    found, problems = {}, []
    for folder in [*list_runs(runs_dir(), problems), *list_runs(compare_dir(), problems)]:
        try:
            doc = read_record(folder)
        except hexlab.HexlabError as err:  # replaced between the listing and this read
            problems.append((folder, str(err)))
            continue
        name = folder.name if folder.parent != compare_dir() else f"{COMPARE_DIR}/{folder.name}"
        label = f"{name} ({doc['strategy']['name']}, gen {doc['generation']}, best {doc['best_fitness']:.2f})"
        found[label] = folder
    st.session_state["skipped_runs"] = problems
    return found


def skipped_runs_notice() -> None:
    """One line about the records :func:`saved_runs` skipped (a corrupt neighbour breaks nothing)."""
    problems = st.session_state.get("skipped_runs") or []
    if problems:
        names = ", ".join(text(folder.name, 40) for folder, _ in problems[:3])
        more = f" and {len(problems) - 3} more" if len(problems) > 3 else ""
        st.caption(f"Skipped {len(problems)} unreadable run record(s) in {runs_dir().name}: {names}{more}.",
                   help="\n\n".join(user_error(msg) for _, msg in problems[:10]))


def zip_folder(folder: Path) -> bytes:
    """A run record folder as zip bytes (for a download button): :func:`hexlab.runs.archive_run`."""
    return archive_run(folder)


def new_run_folder(strategy: str, seed: int) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    return runs_dir() / f"app-{stamp}-{_safe(strategy)}-s{seed}"


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)[:40]


#: The Compare page's runs live in this subfolder of the runs folder, one folder per
#: (strategy, seed, GA settings, readings, robot): the same comparison reuses its folders.
COMPARE_DIR = "compare"
#: At most this many run folders and bytes there; the least recently used are removed first.
MAX_COMPARE_FOLDERS = 48
MAX_COMPARE_BYTES = 64 << 20


def compare_dir() -> Path:
    return runs_dir() / COMPARE_DIR


def compare_folder(strategy: str, seed: int, config: GAConfig) -> Path:
    """The Compare page's folder for this run under the sidebar's readings and the current robot."""
    key = json.dumps({"strategy": strategy, "seed": int(seed), "config": config.to_dict(), "readings": readings(),
                      "robot": robot().to_dict()}, sort_keys=True)
    return compare_dir() / f"{_safe(strategy)}-s{int(seed)}-{hashlib.sha256(key.encode()).hexdigest()[:12]}"


def prune_compare_runs(keep: set[Path]) -> None:
    """Remove the least recently used Compare folders beyond :data:`MAX_COMPARE_FOLDERS` / :data:`MAX_COMPARE_BYTES`.

    Folders in ``keep`` and folders being written (another session's runs) stay.
    """
    root = compare_dir()
    if not root.is_dir():
        return
    folders = []
    for folder in root.iterdir():
        try:
            if folder.is_dir() and not folder.is_symlink():
                files = [p.lstat() for p in folder.rglob("*")]
                folders.append((max([folder.lstat().st_mtime, *(f.st_mtime for f in files)]),
                                sum(f.st_size for f in files), folder))
        except OSError:  # removed meanwhile by another session's prune
            continue
    folders.sort(key=lambda f: f[0], reverse=True)  # newest first
    count, size = len(folders), sum(f[1] for f in folders)
    for _, nbytes, folder in reversed(folders):  # oldest first
        if count <= MAX_COMPARE_FOLDERS and size <= MAX_COMPARE_BYTES:
            break
        if folder in keep:
            continue
        try:
            lock = acquire_lock(folder, "run")
        except hexlab.HexlabError:  # being written by another session
            continue
        try:
            shutil.rmtree(folder, ignore_errors=True)
        finally:
            release_lock(lock)
        count, size = count - 1, size - nbytes


# ------------------------------------------------------------------ evolution jobs


@dataclass
class JobState:
    """What a page shows of a job's last finished generation (sent by the evolution worker)."""

    generation: int
    best_fitness: float
    best_generation: int
    best_lut: np.ndarray  # (18, 9) states
    evaluations: int
    elapsed_s: float
    stop_reason: str | None
    history: list[GenerationStats]  # generations 0..generation


@dataclass
class EvolutionJob:
    """A GA run driven from the page, a slice at a time, by the evolution worker (apps/ga_worker.py).

    It lives in ``st.session_state``, so a rerun (any click) pauses it and the next
    script run carries on where it stopped. The run itself (its :class:`hexlab.runs.Run`,
    record and folder lock) lives in the worker process.
    """

    label: str
    strategy: str
    seed: int
    id: int
    folder: Path
    budget: int  # generations
    population: int
    reproduce: str
    state: JobState | None = None
    done: bool = False
    stopped: bool = False
    wall_s: float = 0.0  # time spent inside advance() (GA plus record saving, in the worker)
    started_at: float = 0.0  # perf_counter at creation; finished_at when done
    finished_at: float | None = None
    stop_requested: bool = False
    error: str | None = None  # one line, if the run failed (e.g. the disk filled up): its last save stands
    # A click reruns the page in a new thread while the old run may still be waiting for a slice:
    # whoever touches the job holds this lock (one per job, so sessions never wait on each other).
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @property
    def generation(self) -> int:
        return -1 if self.state is None else self.state.generation

    @property
    def status(self) -> str:
        if self.stopped or self.error:
            return "stopped"
        return self.state.stop_reason if self.done and self.state is not None else "running"


def readings() -> dict:
    """The paper's readings chosen in the sidebar (the defaults until changed); kept across pages."""
    from hexlab.readings import resolve

    return resolve(st.session_state.get("readings", {}))


_CODE = re.compile(r"``?([^`]+)``?")
_NAME = re.compile(r"\b[a-z]+(?:_[a-z]+)+\b|\b[a-z]+\b")


def strategy_text(name: str) -> str:
    """A strategy's description for a student: each parameter written as its value (under the sidebar's
    readings), not as its code name, e.g. "after all 100 cycles" and "|x| ≤ 300 mm"."""
    from hexlab.fitness import get_strategy

    strategy = get_strategy(name)
    values = {**strategy.defaults, **{k: v for k, v in readings().items() if k in strategy.defaults}}

    def value(match: re.Match) -> str:
        word = match.group(0)
        if word not in values:
            return word
        v = values[word]
        unit = " mm" if word.endswith("_mm") else ""
        return f"{v:g}{unit}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)

    def plain(match: re.Match) -> str:
        return _NAME.sub(value, match.group(1)).replace("<=", "≤").replace(">=", "≥")

    return _CODE.sub(plain, strategy.description)


def readings_control() -> dict:
    """Sidebar expander choosing the paper's open readings (docs/readings.md); returns the full set."""
    from hexlab.readings import PRESETS, READINGS, resolve

    ss = st.session_state
    chosen = ss.setdefault("readings", {})

    def apply_preset() -> None:
        ss["readings"] = dict(PRESETS[ss["readings_preset"]])
        for name in READINGS:
            ss.pop(f"reading_{name}", None)

    with st.sidebar.expander("Readings of the paper"):
        st.caption("Where the paper can be read two ways (docs/readings.md). Used by the Gait page's scores, "
                   "Evolve and Compare.")
        st.selectbox("Preset", list(PRESETS), key="readings_preset", on_change=apply_preset)
        st.button("Reset to the preset", key="readings_reset", on_click=apply_preset)
        for r in READINGS.values():  # plain titles; the code's name, the meaning and the paper's words on hover
            key, value = f"reading_{r.name}", chosen.get(r.name, r.default)
            label, tip = r.title or r.name, f"`{r.name}`: {r.meaning}.\n\n{r.where}: {r.quote}"
            if r.choices:
                chosen[r.name] = st.selectbox(label, r.choices, index=r.choices.index(value), key=key, help=tip)
            elif isinstance(r.default, bool):
                chosen[r.name] = st.checkbox(label, value=value, key=key, help=tip)
            elif isinstance(r.default, int):
                chosen[r.name] = int(st.number_input(f"{label} ({r.unit})" if r.unit else label, min_value=0,
                                                     value=int(value), step=1, key=key, help=tip))
            else:
                chosen[r.name] = float(st.number_input(f"{label} ({r.unit})", min_value=1.0, value=float(value),
                                                       step=100.0, key=key, help=tip))
    return resolve(chosen)


class _Worker:
    """The evolution worker process (apps/ga_worker.py): started on first use, again if it ended.

    One request at a time (the lock): the evolutions of all sessions take turns, a slice each,
    in one process at a lower OS priority, so that the server's pages come first. When the
    process ends (killed, out of memory), the jobs it was running are gone with it; each
    session is told so at its job's next request -- which run, that its last save stands and
    how to go on -- instead of "unknown job", and the next new run starts a new process.
    """

    SCRIPT = Path(__file__).with_name("ga_worker.py")

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self.lock = threading.Lock()
        self.lives = 0  # processes lost so far: a job started in another life than this one is gone
        self.jobs: dict[int, tuple[int, str]] = {}  # job id -> (the life it started in, its folder)
        self.ended = ""  # how the last process that ended did

    def request(self, **req) -> dict:
        with self.lock:
            if self.proc is not None and self.proc.poll() is not None:  # it ended between two requests
                self._lost(self.proc.returncode)
            job = self.jobs.get(req.get("id")) if req.get("op") != "start" else None
            if job is not None and job[0] != self.lives:
                if req["op"] == "stop":
                    del self.jobs[req["id"]]
                    return {"ok": True}  # nothing runs there any more; its last save stands
                raise hexlab.HexlabError(f"the evolution worker process {self.ended}; this run "
                                         f"({text(Path(job[1]).name, 60)}) stopped with it and its last save "
                                         f"stands: start it again to go on (a new worker process takes it)")
            if self.proc is None:
                self.proc = subprocess.Popen([sys.executable, str(self.SCRIPT)], stdin=subprocess.PIPE,
                                             stdout=subprocess.PIPE, text=True, encoding="utf-8")
            try:
                self.proc.stdin.write(json.dumps(req) + "\n")
                self.proc.stdin.flush()
                line = self.proc.stdout.readline()
            except OSError:
                line = ""
            if not line:
                self.proc.kill()
                self._lost(self.proc.wait())
                raise hexlab.HexlabError(f"the evolution worker process {self.ended}; this run stopped and its "
                                         f"last save stands: start it again to go on")
            if req.get("op") == "start":
                self.jobs[req["id"]] = (self.lives, str(req.get("folder", "")))
            elif req.get("op") == "stop":
                self.jobs.pop(req.get("id"), None)
        answer = json.loads(line)
        if not answer["ok"]:
            raise hexlab.HexlabError(answer["error"])
        return answer

    def _lost(self, code: int | None) -> None:
        """The process ended: its jobs are gone (their runs' folders were let go with it)."""
        self.ended = (f"was stopped by signal {-code}" if code is not None and code < 0
                      else f"ended (exit code {code})")
        self.proc = None
        self.lives += 1

    def warm(self) -> None:
        try:
            self.request(op="warm")
        except hexlab.HexlabError:
            pass  # started again on first use


class FairLock:
    """A lock that lets its waiters in in the order they came (``threading.Lock`` promises no order): the
    sessions whose evolutions share a worker take their slices in turn, and none waits behind the others twice."""

    def __init__(self) -> None:
        self._turns = threading.Condition()
        self._next = self._serving = 0

    def __enter__(self) -> None:
        with self._turns:
            ticket, self._next = self._next, self._next + 1
            while ticket != self._serving:
                self._turns.wait()

    def __exit__(self, *exc) -> None:
        with self._turns:
            self._serving += 1
            self._turns.notify_all()


#: Environment of a class server (set by ``hexlab app --class``; apps/serve.py): evolution worker processes,
#: or the Dask scheduler whose workers run the evolutions instead.
WORKERS_ENV, SCHEDULER_ENV = "HEXLAB_APP_WORKERS", "HEXLAB_APP_SCHEDULER"


class _DaskWorker:
    """One evolution worker on a Dask cluster: a :class:`ga_worker.Worker` held by a Dask actor (the runs live
    in the Dask worker's process; the runs folder must be one it can write, e.g. the same machine's)."""

    def __init__(self, actor) -> None:
        self.actor, self.lock = actor, FairLock()

    def request(self, **req) -> dict:
        with self.lock:
            try:
                answer = getattr(self.actor, req["op"])(req).result()
            except (hexlab.HexlabError, OSError, KeyError) as err:
                try:
                    self.actor.fail(req).result()
                except Exception:  # noqa: BLE001 -- the error reported is the first one
                    pass
                raise hexlab.HexlabError(str(err) if not isinstance(err, KeyError) else f"no job {err}") from None
        return {"ok": True, **(answer or {})}

    def warm(self) -> None:
        try:
            self.request(op="warm")
        except hexlab.HexlabError:
            pass


class _Workers:
    """Where the evolutions run: one worker process (the default), ``HEXLAB_APP_WORKERS`` of them (a class
    server: one per core), or actors on the Dask cluster ``HEXLAB_APP_SCHEDULER`` names (one per worker thread).

    A job stays on the worker it started on (its run lives there); a new job goes to the worker with the
    fewest jobs; each worker serves its jobs' slices first come, first served (:class:`FairLock`).
    """

    def __init__(self) -> None:
        self.workers: list | None = None
        self.jobs: dict[int, object] = {}  # job id -> its worker
        self.lock = threading.Lock()

    def _ready(self) -> list:
        with self.lock:
            if self.workers is None:
                self.workers = self._dask() if os.environ.get(SCHEDULER_ENV) else self._processes()
            return self.workers

    @staticmethod
    def _processes() -> list:
        workers = [_Worker() for _ in range(max(1, int(os.environ.get(WORKERS_ENV) or 1)))]
        for worker in workers:
            worker.lock = FairLock()
        return workers

    @staticmethod
    def _dask() -> list:
        from hexlab.extras import require

        require("studies", "evolutions on a Dask cluster")
        from distributed import Client

        import ga_worker

        client = Client(os.environ[SCHEDULER_ENV], timeout=10)
        client.upload_file(ga_worker.__file__)  # the cluster needs hexlab installed, and this one file
        slots = [addr for addr, threads in client.nthreads().items() for _ in range(threads)]
        if not slots:
            raise hexlab.HexlabError(f"the Dask cluster at {os.environ[SCHEDULER_ENV]} has no workers")
        return [_DaskWorker(client.submit(ga_worker.Worker, actor=True, workers=[addr], pure=False).result())
                for addr in slots]

    def request(self, **req) -> dict:
        workers = self._ready()
        if req["op"] == "start":
            with self.lock:
                load = [sum(1 for w in self.jobs.values() if w is worker) for worker in workers]
                worker = workers[load.index(min(load))]
                self.jobs[req["id"]] = worker
        else:
            worker = self.jobs.get(req.get("id"), workers[0])
        try:
            answer = worker.request(**req)
        except hexlab.HexlabError:
            self.jobs.pop(req.get("id"), None)  # the worker forgot it (a failed request closes its run)
            raise
        if req["op"] == "stop" or answer.get("done"):
            self.jobs.pop(req.get("id"), None)
        return answer

    def warm(self) -> None:
        for worker in self._ready():
            worker.warm()


_WORKER = _Workers()
_JOB_IDS = itertools.count(1)
#: Jobs whose session is gone (the EvolutionJob was collected): the worker saves and closes their runs.
_DROPPED: queue.SimpleQueue = queue.SimpleQueue()


def _close_dropped() -> None:
    while True:
        job_id = _DROPPED.get()
        try:
            _WORKER.request(op="stop", id=job_id)
        except hexlab.HexlabError:
            pass


threading.Thread(target=_close_dropped, name="hexlab-dropped-jobs", daemon=True).start()
#: Most runs one Compare click may start (each is a run folder).
MAX_COMPARE_RUNS = 24


def start_job(strategy: str, seed: int, population: int, generations: int, label: str | None = None,
              reuse: bool = False, transfer: dict | None = None) -> EvolutionJob:
    """Create a run record and its GA loop (nothing is evaluated yet), under the sidebar's readings.

    ``transfer``: a :class:`hexlab.transfer.TransferConfig` as a dict (the Evolve page's
    transfer options), recorded in the run; ``None``: the model alone.

    ``reuse`` (the Compare page): the run lives in its :func:`compare_folder`; if that holds this
    very run, it is reopened (a finished one is shown as it is, a stopped one continues).

    Raises:
        HexlabError: the runs folder cannot be written (read-only, full, a file), or another
            session is running the same Compare run.
    """
    config = GAConfig(population_size=int(population), generations=int(generations))
    folder = compare_folder(strategy, seed, config) if reuse else new_run_folder(strategy, seed)
    job_id = next(_JOB_IDS)
    answer = _WORKER.request(op="start", id=job_id, folder=str(folder), strategy=strategy, seed=int(seed),
                             config=config.to_dict(), robot=robot().to_dict(), readings=readings(), reuse=reuse,
                             transfer=transfer)
    job = EvolutionJob(label=label or f"{strategy} s{seed}", strategy=strategy, seed=int(seed), id=job_id,
                       folder=folder, budget=config.generations, population=config.population_size,
                       reproduce=answer["reproduce"], started_at=time.perf_counter())
    # A session that ends drops its jobs: then the worker saves their runs and frees their folders
    # (a queue, not a request: the collector may run while this thread holds the worker's lock).
    weakref.finalize(job, _DROPPED.put, job_id)
    _take(job, answer["state"])
    return job


def _take(job: EvolutionJob, state: dict | None) -> None:
    if state is None:
        return
    rows = [GenerationStats(**row) for row in state.pop("rows")]
    history = (job.state.history if job.state is not None else []) + rows
    job.state = JobState(**{**state, "best_lut": np.asarray(state["best_lut"]), "history": history})


def advance(job: EvolutionJob, budget_s: float) -> None:
    """Run generations for about ``budget_s`` seconds (at least one), unless a stop was requested."""
    start = time.perf_counter()
    with job.lock:
        if job.done:
            return
        if job.stop_requested:
            _stop_locked(job)
            return
        try:
            answer = _WORKER.request(op="advance", id=job.id, budget_s=budget_s)
        except hexlab.HexlabError as err:  # e.g. the disk filled up: the last save stands
            job.error = f"The run stopped: {user_error(err)}"
            job.done = True
        else:
            _take(job, answer["state"])
            job.done = answer["done"]
        job.wall_s += time.perf_counter() - start
        if job.done and job.finished_at is None:
            job.finished_at = time.perf_counter()


def stop_job(job: EvolutionJob) -> None:
    """Stop after the last finished generation and save the record (status ``stopped``).

    Safe to call from a button callback while another script run is advancing the job.
    """
    job.stop_requested = True
    with job.lock:
        if not job.done:
            _stop_locked(job)


def _stop_locked(job: EvolutionJob) -> None:
    try:
        _WORKER.request(op="stop", id=job.id)
    except hexlab.HexlabError as err:
        job.error = f"The run stopped: {user_error(err)}"
    job.done = job.stopped = True
    job.finished_at = time.perf_counter()


def run_to_end(jobs: list[EvolutionJob], on_update) -> None:
    """Advance unfinished ``jobs`` in turn, calling ``on_update()`` after every slice.

    A click elsewhere interrupts this loop (Streamlit reruns the script); the jobs
    keep their state in the session and the next run of the page resumes them.
    """
    for job in jobs:
        while not job.done:
            advance(job, UPDATE_EVERY_S)
            on_update()


def job_gait(job: EvolutionJob) -> hexlab.Gait:
    return hexlab.Gait(np.asarray(job.state.best_lut), name=f"{job.label} best (gen {job.state.best_generation})")


@dataclass(frozen=True)
class LoadedRun:
    """A saved run record shown on the Compare page."""

    label: str
    strategy: str
    curve: dict
    gait: hexlab.Gait
    folder: Path


def load_run(folder: Path) -> LoadedRun:
    record = read_record(folder)  # one consistent snapshot: curve and best gait from one checkpoint
    if record["best_states"] is None:
        raise hexlab.HexlabError(f"{folder.name}: no generation saved yet")
    rows = record["history"]
    curve = {k: np.array([getattr(r, k) for r in rows], dtype=float) for k in ("generation", "best", "mean", "std")}
    return LoadedRun(label=folder.name, strategy=record["strategy"]["name"], curve=curve,
                     gait=hexlab.Gait(record["best_states"], name=f"{folder.name} best"), folder=folder)


def fitness_history(job: EvolutionJob) -> dict[str, np.ndarray]:
    """``generation``, ``best``, ``mean``, ``std`` columns of the job's generations so far (Figure 6)."""
    rows = job.state.history if job.state is not None else ()
    return {k: np.array([getattr(r, k) for r in rows], dtype=float) for k in ("generation", "best", "mean", "std")}
