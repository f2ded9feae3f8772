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
import json
import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
import streamlit as st

import hexlab
from hexlab.evolution import GAConfig, GAState
from hexlab.fileio import printable
from hexlab.runs import Run, archive_run, list_runs, read_record

#: Folder for run records written by the app (override with HEXLAB_RUNS_DIR).
RUNS_ENV = "HEXLAB_RUNS_DIR"
#: Smallest population the GA accepts with its default 5 mutants (the widgets' minimum).
MIN_POPULATION = GAConfig().mutants
#: The GA is advanced in slices of about this long between screen updates (s).
UPDATE_EVERY_S = 0.25


# ------------------------------------------------------------------ start-up


@st.cache_resource(show_spinner="Preparing the model (once per server start)…")
def warm_up() -> float:
    """Run each compiled kernel once (static pose, a walk, a batch evaluation and its scores); seconds taken.

    numba compiles (or loads from its cache) on first use; doing it here keeps the first slider
    move or Start press as fast as the later ones.
    """
    start = time.perf_counter()
    model = hexlab.default_robot()
    hexlab.static_pose(model, np.zeros((6, 3)))
    hexlab.simulate(model, hexlab.load_preset("tripod"), cycles=1)
    summary = hexlab.evaluate_gaits(model, np.random.default_rng(0).integers(0, model.states, size=(8, 18, 9)))
    for name in hexlab.fitness.strategy_names():
        hexlab.fitness.get_strategy(name)(summary)
    return time.perf_counter() - start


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
    """A cache key for a robot's geometry."""
    return json.dumps(r.to_dict(), sort_keys=True)


def current_gait() -> hexlab.Gait:
    ss = st.session_state
    if "gait" not in ss:
        ss["gait"] = hexlab.load_preset("tripod")
        ss["gait_version"] = 0
    return ss["gait"]


#: Gaits kept for Undo (each change pushes the gait it replaces).
UNDO_DEPTH = 100


def remember(gait: hexlab.Gait) -> None:
    """Push ``gait`` (about to be replaced) onto the Undo history."""
    history = st.session_state.setdefault("gait_undo", [])
    history.append(gait)
    del history[:-UNDO_DEPTH]


def set_gait(gait: hexlab.Gait, notice: str | None = None, *, undoable: bool = True) -> None:
    """Replace the session's gait (and reset the grid editor, whose edits are relative to it)."""
    ss = st.session_state
    if undoable and "gait" in ss and ss["gait"] != gait:
        remember(ss["gait"])
    ss["gait"] = gait
    ss["gait_version"] = ss.get("gait_version", 0) + 1
    if notice:
        ss["gait_notice"] = ("success", notice)


def undo_gait() -> bool:
    """Go back to the gait before the last change; False if there is nothing to undo."""
    history = st.session_state.get("gait_undo", [])
    if not history:
        return False
    set_gait(history.pop(), undoable=False)
    return True


def notify(kind: str, message: str) -> None:
    """Queue a message (``"success"``, ``"error"``, ``"info"``) for the next Gait page render."""
    st.session_state["gait_notice"] = (kind, message)


def show_notice() -> None:
    notice = st.session_state.pop("gait_notice", None)
    if notice:
        getattr(st, notice[0])(notice[1])


# ------------------------------------------------------------------ run records


def runs_dir() -> Path:
    return Path(os.environ.get(RUNS_ENV, "runs"))


def saved_runs() -> dict[str, Path]:
    """Run records under :func:`runs_dir` (:func:`hexlab.runs.list_runs`), newest first: label -> folder.

    Unreadable records are skipped; :func:`skipped_runs` says which and why.
    """
    found, problems = {}, []
    for folder in list_runs(runs_dir(), problems):
        try:
            doc = read_record(folder)
        except hexlab.HexlabError as err:  # replaced between the listing and this read
            problems.append((folder, str(err)))
            continue
        label = (f"{folder.name} ({doc['strategy']['name']}, gen {doc['generation']}, "
                 f"best {doc['best_fitness']:.2f})")
        found[label] = folder
    st.session_state["skipped_runs"] = problems
    return found


def skipped_runs_notice() -> None:
    """One line about the records :func:`saved_runs` skipped (a corrupt neighbour breaks nothing)."""
    problems = st.session_state.get("skipped_runs") or []
    if problems:
        names = ", ".join(printable(folder.name, 40) for folder, _ in problems[:3])
        more = f" and {len(problems) - 3} more" if len(problems) > 3 else ""
        st.caption(f"Skipped {len(problems)} unreadable run record(s) in {runs_dir()}: {names}{more}.",
                   help="\n\n".join(printable(msg, 300) for _, msg in problems[:10]))


def zip_folder(folder: Path) -> bytes:
    """A run record folder as zip bytes (for a download button): :func:`hexlab.runs.archive_run`."""
    return archive_run(folder)


def new_run_folder(strategy: str, seed: int) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    return runs_dir() / f"app-{stamp}-{strategy}-s{seed}"


# ------------------------------------------------------------------ evolution jobs


@dataclass
class EvolutionJob:
    """A GA run driven from the page: the caller-owned loop of :class:`hexlab.runs.Run`.

    It lives in ``st.session_state`` and is advanced a slice at a time, so a rerun
    (any click) pauses it and the next script run carries on where it stopped.
    """

    label: str
    strategy: str
    seed: int
    run: Run
    generations: Iterator[GAState]
    state: GAState | None = None
    done: bool = False
    stopped: bool = False
    wall_s: float = 0.0  # time spent inside advance() (GA plus record saving)
    started_at: float = 0.0  # perf_counter at creation; finished_at when done
    finished_at: float | None = None
    stop_requested: bool = False
    # A click reruns the page in a new thread while the old run may still be inside a generation:
    # whoever touches the GA loop holds this lock (one per job, so sessions never wait on each other).
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @property
    def budget(self) -> int:
        return self.run.ga.config.generations

    @property
    def generation(self) -> int:
        return -1 if self.state is None else self.state.generation

    @property
    def folder(self) -> Path:
        return self.run.run_dir

    @property
    def status(self) -> str:
        if self.stopped:
            return "stopped"
        return self.state.stop_reason if self.done and self.state is not None else "running"


def readings() -> dict:
    """The paper's readings chosen in the sidebar (the defaults until changed); kept across pages."""
    from hexlab.readings import resolve

    return resolve(st.session_state.get("readings", {}))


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
        for r in READINGS.values():
            key, value, tip = f"reading_{r.name}", chosen.get(r.name, r.default), f"{r.where}: {r.quote}"
            if r.choices:
                chosen[r.name] = st.selectbox(r.name, r.choices, index=r.choices.index(value), key=key, help=tip)
            elif isinstance(r.default, bool):
                chosen[r.name] = st.checkbox(r.name, value=value, key=key, help=tip)
            elif isinstance(r.default, int):
                chosen[r.name] = int(st.number_input(r.name, min_value=0, value=int(value), step=1, key=key, help=tip))
            else:
                chosen[r.name] = float(st.number_input(f"{r.name} ({r.unit})", min_value=1.0, value=float(value),
                                                       step=100.0, key=key, help=tip))
    return resolve(chosen)


def start_job(strategy: str, seed: int, population: int, generations: int, label: str | None = None) -> EvolutionJob:
    """Create a run record and its GA loop (nothing is evaluated yet), under the sidebar's readings."""
    config = GAConfig(population_size=int(population), generations=int(generations))
    run = Run.create(new_run_folder(strategy, seed), strategy=strategy, config=config, seed=int(seed),
                     robot=robot(), checkpoint_every=25, command=["hexlab app"], readings=readings())
    return EvolutionJob(label=label or f"{strategy} s{seed}", strategy=strategy, seed=int(seed), run=run,
                        generations=run.generations(), started_at=time.perf_counter())


#: Evolutions advance one slice at a time across all sessions of this server: with several
#: students evolving, their runs take turns instead of all fighting for the cores, so the
#: other pages stay responsive.
_GA_SLOT = threading.Lock()
#: Most runs one Compare click may start (each is a run folder).
MAX_COMPARE_RUNS = 24


def advance(job: EvolutionJob, budget_s: float) -> None:
    """Run generations for about ``budget_s`` seconds (at least one), unless a stop was requested.

    Slices of all sessions are queued on one server-wide slot (:data:`_GA_SLOT`).
    """
    with _GA_SLOT:
        _advance(job, budget_s)


def _advance(job: EvolutionJob, budget_s: float) -> None:
    start = time.perf_counter()
    with job.lock:
        while not job.done:
            if job.stop_requested:
                _stop_locked(job)
                break
            try:
                state = next(job.generations)
            except StopIteration:
                job.done = True
                break
            job.state = state
            job.done = state.stop_reason is not None
            if time.perf_counter() - start >= budget_s:
                break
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
    job.generations.close()
    job.run.close("stopped")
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
