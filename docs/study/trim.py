"""Commit a finished sweep as docs/study: ``python docs/study/trim.py SWEEP`` (after `hexlab report SWEEP`).

Copies the sweep's ``study.json``, ``runs.parquet``, ``generations.parquet``, ``report.html`` and
``summary.md`` into docs/study/, and each run's record trimmed to ``records/<run_id>/``: the run's
manifest with its final progress (status, stop reason, generation, best fitness and generation,
timings, from :func:`hexlab.runs.read_record`) and its best gait beside it as ``best_gait.json``.
That is the version-1 layout (progress in the manifest), which every reader of run records reads
and :func:`hexlab.study.verify_study` checks (final values; the curve at its last row); the
manifest keeps every other key the run wrote (``model_version``, readings, sessions). The
per-generation log, checkpoint and populations (about 200 kB a run) are left out: the curves are
in generations.parquet, and the sweep command recreates the full folders.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent
FILES = ("study.json", "runs.parquet", "generations.parquet", "report.html", "summary.md")
PROGRESS = ("status", "stop_reason", "generation", "best_fitness", "best_generation", "best_gait", "timings")


def trim(run_dir: Path, out: Path) -> None:
    """Write ``run_dir``'s trimmed record into the folder ``out`` (replaced)."""
    from hexlab.fileio import atomic_write_json
    from hexlab.runs import LEGACY_BEST, MANIFEST, read_manifest, read_record

    record = read_record(run_dir)
    if record["status"] != "finished":
        raise SystemExit(f"{run_dir}: the run is {record['status']}, not finished; finish the sweep first")
    manifest = read_manifest(run_dir)
    manifest.update({k: record[k] for k in PROGRESS}, version=1)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    atomic_write_json(out / MANIFEST, manifest)
    shutil.copyfile(run_dir / record["best_gait"], out / LEGACY_BEST)
    again = read_record(out)  # the trimmed record reads back as the run it came from
    assert again["best_states"] == record["best_states"] and again["best_fitness"] == record["best_fitness"]


def main() -> None:
    import json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path, help="the sweep folder (docs/study.md's command)")
    sweep = parser.parse_args().sweep
    missing = [name for name in FILES if not (sweep / name).is_file()]
    if missing:
        raise SystemExit(f"{sweep}: no {missing[0]} (run the sweep and `hexlab report {sweep} --markdown "
                         f"{sweep}/summary.md` first)")
    runs = json.loads((sweep / "study.json").read_text(encoding="utf-8"))["runs"]
    for name in FILES:
        shutil.copyfile(sweep / name, HERE / name)
    shutil.rmtree(HERE / "records", ignore_errors=True)
    for run_id in runs:
        trim(sweep / "runs" / run_id, HERE / "records" / run_id)
    print(f"docs/study: {len(runs)} trimmed records and the tables of {sweep}")


if __name__ == "__main__":
    main()
