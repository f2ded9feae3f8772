"""Studies checked before they are trusted: report verifies its tables against the run records, sweep checks first."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexlab.errors import HexlabError, RunRecordError
from hexlab.report import build_report
from hexlab.study import GENERATIONS_TABLE, RUNS_TABLE, STUDY_FILE, StudySpec, run_study, verify_study

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests" / "hostile"))
import forgeries  # noqa: E402  (tests/hostile/forgeries.py)
from forgeries import _set_cell, edit_table  # noqa: E402


def spec(**kw) -> StudySpec:
    kw.setdefault("settings", {"population_size": 8})
    return StudySpec.build(kw.pop("strategies", ["distance", "paper"]), kw.pop("seeds", [1, 2]), generations=3, **kw)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "s"
    run_study(out, spec(), workers=1)
    return out


@pytest.fixture
def study(built, tmp_path):
    out = tmp_path / "s"
    shutil.copytree(built, out)
    return out


def snapshot(folder: Path) -> dict[str, bytes]:
    return {name: (folder / name).read_bytes() for name in (STUDY_FILE, RUNS_TABLE, GENERATIONS_TABLE)}


def hexlab(*args):
    return subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def one_line(proc) -> str:
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    return proc.stderr.strip()


# ------------------------------------------------------------------ report: finding 10


def test_an_untouched_study_verifies(study):
    spec_, doc, runs, generations, trimmed = verify_study(study)
    assert list(runs["run_id"]) == [r.run_id for r in spec_.runs()] and trimmed == []
    assert len(generations) == 4 * 4
    assert "checked against the 4 run records" in _page(study)


def _page(study) -> str:
    from hexlab.report import render_html

    return render_html(build_report(study, target=50.0), "t")


@pytest.mark.parametrize("name", list(forgeries.STUDY))
def test_report_refuses_a_study_whose_tables_or_grid_were_forged(study, name):
    forge, words = forgeries.STUDY[name]
    forge(study)
    with pytest.raises(HexlabError) as info:
        build_report(study, target=50.0)
    text = str(info.value)
    assert words in text and "\n" not in text, text
    assert any(f in text for f in (STUDY_FILE, RUNS_TABLE, GENERATIONS_TABLE, "runs/"))


def test_cli_report_of_a_forged_study_is_one_line_and_writes_no_page(study):
    forgeries.STUDY["best fitness edited"][0](study)
    line = one_line(hexlab("report", study))
    assert "runs.parquet does not match the run records" in line
    assert not (study / "report.html").exists()


def test_the_committed_study_verifies_against_its_trimmed_records():
    spec_, _, runs, _, trimmed = verify_study(REPO / "docs" / "study")
    assert len(trimmed) == len(runs) == 40 == len(spec_.runs())


def test_a_trimmed_records_final_values_are_still_checked(tmp_path):
    study = tmp_path / "study"
    shutil.copytree(REPO / "docs" / "study", study, ignore=shutil.ignore_patterns("report.html"))
    edit_table(study / RUNS_TABLE, _set_cell("best_fitness", 99.0, row=3))
    with pytest.raises(RunRecordError, match="best_fitness is 99.0 in the table"):
        verify_study(study)


# ------------------------------------------------------------------ sweep: finding 11


def test_sweep_refuses_a_mismatched_run_before_writing_anything(study):
    before = snapshot(study)
    line = one_line(hexlab("sweep", "--strategies", "paper", "--seeds", "1", "--generations", "3", "--set",
                           "population_size=50", "--workers", "1", "--quiet", "--out", study))
    assert "holds a study with 3 recorded run(s) this grid leaves out" in line and "nothing was written" in line
    assert snapshot(study) == before
    # the same 2x2 grid with other settings: the first run that differs is named, nothing is written
    line = one_line(hexlab("sweep", "--strategies", "distance,paper", "--seeds", "1-2", "--generations", "3",
                           "--set", "population_size=50", "--workers", "1", "--quiet", "--out", study))
    assert "distance-seed001 holds a different run (GA settings differ)" in line
    assert snapshot(study) == before
    verify_study(study)  # and the study is still whole


def test_sweep_refuses_a_corrupt_run_record_before_writing_anything(study):
    before = snapshot(study)
    (study / "runs" / "paper-seed002" / "checkpoint.json").write_text("{}")
    with pytest.raises(RunRecordError, match="paper-seed002"):
        run_study(study, spec(), workers=1)
    assert snapshot(study) == before


def test_sweep_may_add_runs_to_a_study(study):
    result = run_study(study, spec(seeds=[1, 2, 3]), workers=1)
    assert result.count("skipped") == 4 and result.count("created") == 2
    assert len(verify_study(study)[2]) == 6


def _workers_importing(pid: int) -> bool:
    """Both worker processes run Python and have its Ctrl-C handler (SigCgt): they are importing."""
    try:
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
        ready = 0
        for child in children:
            if "spawn_main" not in Path(f"/proc/{child}/cmdline").read_text(errors="replace"):
                continue  # the resource tracker, or not exec'd yet
            status = Path(f"/proc/{child}/status").read_text()
            caught = int(status.split("SigCgt:")[1].split()[0], 16)
            ready += bool(caught & (1 << (signal.SIGINT - 1)))
        return ready >= 2
    except (OSError, IndexError, ValueError):
        return False


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc")
def test_ctrl_c_while_the_workers_start_is_one_line_without_tracebacks(tmp_path):
    """A terminal's Ctrl-C (SIGINT to the process group) at a named instant: both worker processes run
    Python, with its Ctrl-C handler installed, and are still importing (numpy, hexlab: about a second).

    Before, 26 of 80 Ctrl-Cs at start-up printed multiprocessing tracebacks from the workers.
    """
    out = tmp_path / "study"
    proc = subprocess.Popen([sys.executable, "-m", "hexlab", "sweep", "--strategies", "distance,paper", "--seeds",
                             "1", "--generations", "3", "--set", "population_size=8", "--workers", "2", "--quiet",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and not _workers_importing(proc.pid):
        time.sleep(0.002)
    assert proc.poll() is None, "the sweep ended before its workers started"
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines() == [err.strip()] and "Run the same command again to continue" in err


PLUGIN = """
from hexlab.fitness import FitnessResult, register_strategy

@register_strategy("forward_i28")
def forward(summary, *, scale_mm=10.0):
    return FitnessResult(total=summary.dy_mm / scale_mm, components={"dy_mm": summary.dy_mm})
"""


def test_a_plug_in_strategy_study_is_reported_with_its_plugin_named(tmp_path, capsys):
    """study.json's plugins are never imported: the report names the flag that loads one."""
    from hexlab.cli import main

    plugin = tmp_path / "forward_plugin.py"
    plugin.write_text(PLUGIN)
    out = tmp_path / "study"
    sweep = hexlab("sweep", "--strategies", "forward_i28", "--seeds", "1", "--generations", "2", "--set",
                   "population_size=8", "--workers", "1", "--plugin", plugin, "--quiet", "--out", out)
    assert sweep.returncode == 0, sweep.stderr
    assert main(["report", str(out), "--out", str(tmp_path / "r.html")]) == 2  # in this process: not registered
    err = capsys.readouterr().err
    assert "unknown fitness strategy 'forward_i28'" in err and "--plugin FILE" in err and str(plugin) in err
    report = hexlab("report", out, "--out", tmp_path / "r.html", "--plugin", plugin)
    assert report.returncode == 0, report.stderr
    assert (tmp_path / "r.html").is_file()


from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pick=st.integers(0, 10_000), value=st.sampled_from(forgeries.JUNK_VALUES), delete=st.booleans())
def test_fuzz_study_description_values(built, tmp_path, pick, value, delete):
    """Any one value of study.json replaced (or deleted): the report's check gives the study or one line."""
    import json

    folder = tmp_path / "s"
    if not folder.exists():
        shutil.copytree(built, folder)
    doc = json.loads((built / STUDY_FILE).read_text())
    forgeries.forge_value(doc, pick, value, delete)
    (folder / STUDY_FILE).write_text(json.dumps(doc))
    try:
        verify_study(folder)
    except RunRecordError as err:
        assert "\n" not in str(err)
