"""docs/reproducibility.md: its tables are the committed measurement, its claims hold there and on this machine."""

from __future__ import annotations

import importlib.util
import json
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from hexlab.numerics import numerics

ROOT = Path(__file__).resolve().parents[1]
HERE = ROOT / "docs" / "reproducibility"
spec = importlib.util.spec_from_file_location("reproducibility_measure", HERE / "measure.py")
measure = importlib.util.module_from_spec(spec)
spec.loader.exec_module(measure)
COMMITTED = json.loads((HERE / "numerics.json").read_text())
DISCRETE = ("static.triangle", "static.support", *measure._WALK_COUNTS)
KERNEL = ("static.", "walk_")


def outputs(result, variant, keys):
    return {k: r for k, r in result["variants"][variant]["outputs"].items() if measure._matches(k, keys)}


def check_claims(result, mm_bound, best_bound):
    """What the page says of the variants, on one measurement."""
    for variant in result["variants"]:  # no variant changes a discrete decision
        assert all(r["differ"] == 0 for r in outputs(result, variant, DISCRETE).values()), variant
    assert all(r["differ"] == 0 for r in outputs(result, "numpy_baseline", KERNEL).values())  # numpy: fitness only
    assert any(r["differ"] for r in outputs(result, "numpy_baseline", ("fitness_",)).values())
    libm = outputs(result, "libm_no_fma", KERNEL)
    assert any(r["differ"] for r in libm.values())  # the C library's builds do reach the model's outputs ...
    assert max(r.get("max_abs", 0.0) for r in libm.values()) <= mm_bound  # ... in its last digits
    for variant in ("numpy_baseline", "libm_no_fma"):
        best = outputs(result, variant, ("ga_seed",))
        assert max(r.get("max_abs", 0.0) for k, r in best.items() if k.endswith(".best")) <= best_bound


def test_the_tables_are_the_committed_measurement():
    assert not COMMITTED["quick"] and set(COMMITTED["variants"]) == {"numpy_baseline", "libm_no_fma", "numba_generic"}
    text = (ROOT / "docs" / "reproducibility.md").read_text()
    assert measure.render(COMMITTED) in text, "docs/reproducibility.md differs: run measure.py --render"


def test_the_pages_claims_hold_in_the_committed_measurement():
    check_claims(COMMITTED, mm_bound=9.1e-13, best_bound=3e-14)  # the figures the page quotes
    ends = [r["last_generation_genes_differ"] for v in COMMITTED["variants"].values()
            for r in v["outputs"].values() if "generations" in r]
    assert max(ends) == 8 and all(r["genes"] == 16200 for v in COMMITTED["variants"].values()
                                  for r in v["outputs"].values() if "generations" in r)
    walk = [r for k, r in outputs(COMMITTED, "libm_no_fma", ("walk_",)).items() if not measure._matches(k, DISCRETE)]
    assert round(sum(r["values"] for r in walk) / sum(r["differ"] for r in walk)) == 57  # "about 1 in 57"
    generic = COMMITTED["variants"]["numba_generic"]["outputs"]
    assert all(r.get("differ", 0) == 0 and r.get("first_differing_generation") is None for r in generic.values())
    assert any(r["first_differing_generation"] is not None for r in outputs(COMMITTED, "libm_no_fma", ("ga_seed",))
               .values() if "generations" in r)  # "a GA run can take another path"
    assert COMMITTED["host_numerics"]["numpy_simd"] == ["X86_V3"] and COMMITTED["host_numerics"]["libc"] == "glibc 2.36"


def test_the_readmes_figure_is_the_committed_one():
    kernel = outputs(COMMITTED, "libm_no_fma", KERNEL)
    worst = max(r.get("max_abs", 0.0) for r in kernel.values())
    assert worst == kernel["walk_random_paper.slide_mm"]["max_abs"]  # in mm
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert f"by at most {worst:.1e} mm where measured" in readme


@pytest.mark.skipif(platform.machine() != "x86_64" or platform.libc_ver()[0] != "glibc"
                    or "fma" not in Path("/proc/cpuinfo").read_text().split()
                    or "X86_V3" not in numerics()["numpy_simd"], reason="needs glibc, FMA and numpy's X86_V3 loops")
def test_the_claims_hold_on_this_machine(tmp_path):
    """The quick workload under each variant, measured now: the same statements, to issue 12's 1e-9 mm."""
    out = tmp_path / "numerics.json"
    subprocess.run([sys.executable, str(HERE / "measure.py"), "--quick", "--json", str(out)], check=True, timeout=900,
                   capture_output=True)
    result = json.loads(out.read_text())
    assert result["quick"] and set(result["variants"]) == {"numpy_baseline", "libm_no_fma"}
    check_claims(result, mm_bound=1e-9, best_bound=1e-12)
