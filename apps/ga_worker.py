"""The app's evolution worker: one process, at a lower OS priority, runs the GA of every session.

apps/common.py starts it (``python apps/ga_worker.py``) on first use. The GA used to run in
the sessions' script threads, inside the server process: with 4 evolutions running, every
other page waited for the cores and for the interpreter lock they held. Here the pages keep
the server's interpreter to themselves, and the OS serves the server before this process.

One JSON request per line on stdin, one JSON answer per line on stdout (nothing else is
written there). A request names a run folder, a registered strategy, settings and the
robot's geometry (checked by hexlab's robot loader); nothing in it is imported or executed.

=====================================================================  ================================
request                                                                answer
=====================================================================  ================================
``{"op": "start", "id", "folder", "strategy", "seed", "config",``      ``{"ok", "reproduce", "state"}``
``"robot", "readings", "reuse", "transfer"}``
``{"op": "advance", "id", "budget_s"}``                                ``{"ok", "state", "done"}``
``{"op": "stop", "id"}``                                               ``{"ok"}``
``{"op": "warm"}`` (load the compiled kernels)                         ``{"ok"}``
=====================================================================  ================================

``state`` is the last finished generation (``null`` before generation 0) with the history
rows not sent yet; a failed request answers ``{"ok": false, "error": "one line"}`` and
forgets that job (its run is closed: the last save stands).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time

#: Added to this process's niceness (0..19): the server's pages come first.
NICENESS = 10


def _open_or_create(req: dict):
    from hexlab.errors import FolderLockedError, HexlabError
    from hexlab.evolution import GAConfig
    from hexlab.readings import from_manifest
    from hexlab.robot import robot_from_dict
    from hexlab.runs import MANIFEST, Run, apply_readings

    robot = robot_from_dict(req["robot"], source="the app's robot")
    config = GAConfig.from_dict(req["config"])
    strategy, seed, folder = req["strategy"], int(req["seed"]), req["folder"]
    if req["reuse"] and os.path.isfile(os.path.join(folder, MANIFEST)):
        # the Compare page's folder of this very run: reopen it (finished: shown as it is; stopped: continues)
        try:
            run = Run.open(folder, robot=robot)
        except FolderLockedError:  # another session runs it now
            raise
        except HexlabError:  # corrupt, edited or from another hexlab: replaced below
            run = None
        if run is not None:
            readings, _, recorded_config = apply_readings(strategy, None, req["readings"], config)
            manifest = run.manifest
            if (manifest["strategy"]["name"], manifest["seed"], GAConfig.from_dict(manifest["config"]),
                    from_manifest(manifest)) == (strategy, seed, recorded_config, readings):
                return run
            run.close()
    return Run.create(folder, strategy=strategy, config=config, seed=seed, robot=robot, checkpoint_every=25,
                      command=["hexlab app"], readings=req["readings"], overwrite=req["reuse"],
                      transfer=req.get("transfer"))


class Worker:
    def __init__(self) -> None:
        self.jobs: dict[int, list] = {}  # id -> [run, generations, history rows sent]

    def light(self, job: list) -> dict | None:
        state = job[0].state
        if state is None:
            return None
        rows = [dataclasses.asdict(r) for r in state.history[job[2]:]]
        job[2] = len(state.history)
        return {"generation": state.generation, "best_fitness": state.best_fitness,
                "best_generation": state.best_generation, "best_lut": state.best_lut.tolist(),
                "evaluations": state.evaluations, "elapsed_s": state.elapsed_s, "stop_reason": state.stop_reason,
                "rows": rows}

    def start(self, req: dict) -> dict:
        run = _open_or_create(req)
        job = self.jobs[req["id"]] = [run, run.generations(), 0]
        return {"reproduce": run.manifest.get("reproduce", ""), "state": self.light(job)}

    def advance(self, req: dict) -> dict:
        job = self.jobs[req["id"]]
        start, done = time.perf_counter(), False
        while not done:
            try:
                done = next(job[1]).stop_reason is not None
            except StopIteration:  # also a reopened run that was already finished
                done = True
            if time.perf_counter() - start >= req["budget_s"]:
                break
        if done:
            del self.jobs[req["id"]]
        return {"state": self.light(job), "done": done}

    def warm(self, req: dict) -> dict:
        """Load the compiled kernels now (numba's cache), not at the first Start."""
        import numpy as np

        import hexlab

        robot = hexlab.default_robot()
        hexlab.evaluate_gaits(robot, np.random.default_rng(0).integers(0, robot.states, size=(8, 18, 9)))
        return {}

    def stop(self, req: dict) -> dict:
        job = self.jobs.pop(req["id"], None)
        if job is not None:
            job[1].close()
            job[0].close("stopped")
        return {}

    def fail(self, req: dict) -> None:
        job = self.jobs.pop(req.get("id"), None)
        if job is not None:
            try:
                job[0].close("failed")  # releases the folder even if this save fails too
            except Exception:  # noqa: BLE001 -- the error being reported is the first one
                pass


def main() -> None:
    from hexlab.errors import HexlabError

    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w", encoding="utf-8")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a stray print goes to the server's console
    try:
        os.nice(NICENESS)
    except (AttributeError, OSError):
        pass
    worker = Worker()
    for line in sys.stdin:
        req = json.loads(line)
        try:
            handler = {"start": worker.start, "advance": worker.advance, "stop": worker.stop, "warm": worker.warm}
            answer = {"ok": True, **handler[req["op"]](req)}
        except (HexlabError, OSError, KeyError) as err:
            worker.fail(req)
            answer = {"ok": False, "error": str(err) if not isinstance(err, KeyError) else
                      f"the evolution worker has no job or request {err} (it ended, or was started again)"}
        answers.write(json.dumps(answer) + "\n")
        answers.flush()
    for job in worker.jobs.values():  # the server is gone (our stdin closed): save what runs
        job[0].close("interrupted")


if __name__ == "__main__":
    main()
