"""docs/reproducibility.md: its tables are the committed measurement, and its claim -- identical bits under every
floating-point variant -- holds there and, measured now, on the machine the suite runs on."""

from __future__ import annotations

import importlib.util
import json
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from hexlab.numerics import MODEL_VERSION

ROOT = Path(__file__).resolve().parents[1]
HERE = ROOT / "docs" / "reproducibility"
spec = importlib.util.spec_from_file_location("reproducibility_measure", HERE / "measure.py")
measure = importlib.util.module_from_spec(spec)
spec.loader.exec_module(measure)
COMMITTED = json.loads((HERE / "numerics.json").read_text())


def assert_identical(result) -> None:
    """Every output of every variant has the host's bits, and every GA keeps the host's populations."""
    for name, variant in result["variants"].items():
        for output, row in variant["outputs"].items():
            if "generations" in row:
                assert row["first_differing_generation"] is None and row["last_generation_genes_differ"] == 0, \
                    (name, output)
            else:
                assert row["differ"] == 0, (name, output, row)


def test_the_tables_are_the_committed_measurement():
    from hexlab.docblocks import parse_blocks

    assert not COMMITTED["quick"] and COMMITTED["model_version"] == MODEL_VERSION
    assert set(COMMITTED["variants"]) == set(measure.VARIANTS) - {"host"}
    funcs = {b.func for b in parse_blocks((ROOT / "docs" / "reproducibility.md").read_text())}
    assert {"docs/reproducibility/measure.py:variants_table", "docs/reproducibility/measure.py:versus_table"} <= funcs
    # tests/test_docblocks.py checks that every block holds what its renderer gives from the committed file


def test_every_variant_gave_the_same_bits_in_the_committed_measurement():
    assert_identical(COMMITTED)
    populations = [r for v in COMMITTED["variants"].values() for r in v["outputs"].values() if "generations" in r]
    assert len(populations) == 3 * len(COMMITTED["variants"]) and all(r["generations"] == 701 for r in populations)
    assert {"X86_V4", "AVX512_ICL"} <= set(COMMITTED["host_numerics"]["numpy_simd"])  # measured on AVX-512


def test_the_model_change_is_the_documented_size():
    """Version 2 against version 1 on the host: the continuous outputs moved in their last digits only."""
    outputs = COMMITTED["versus"]["outputs"]
    continuous = [r for k, r in outputs.items() if "max_abs" in r and not k.startswith("ga_seed")]
    assert continuous and max(r["max_abs"] for r in continuous) < 1e-9  # mm, deg or fitness points


@pytest.mark.skipif(platform.machine() != "x86_64" or platform.libc_ver()[0] != "glibc",
                    reason="the variants are glibc's and numpy's x86-64 builds")
def test_the_same_bits_on_this_machine_under_the_quick_variants(tmp_path):
    out = tmp_path / "numerics.json"
    subprocess.run([sys.executable, str(HERE / "measure.py"), "--quick", "--json", str(out)], check=True, timeout=900,
                   capture_output=True)
    result = json.loads(out.read_text())
    assert result["quick"] and set(result["variants"]) == set(measure.QUICK_VARIANTS)
    assert_identical(result)
