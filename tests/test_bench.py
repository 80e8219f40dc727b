"""The benchmark command runs and its engine and reference agree (speed itself is not asserted)."""
import json

import pytest

from taichi_flap.tools import bench
from taichi_flap.model.parameters import I_WEAVING_SHAPE_K, N_PARAMETERS
from taichi_flap.cli import main

STAGES = ["kinematics", "induction", "forces+moments", "reductions"]


def test_bench_runs_and_engine_agrees_with_reference(tmp_path, capsys, engine):
    out = tmp_path / "bench.json"
    assert main(["bench", "--particles", "6", "--span", "8", "--steps", "40", "--repeats", "1",
                 "--reference-particles", "2", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "whole" in printed and "ratio" in printed
    result = json.loads(out.read_text())
    rows = {r["stage"]: r for r in result["rows"]}
    assert list(rows) == STAGES + ["whole", "induction (thesis)", "whole (thesis)"]
    # the thesis iteration's whole run is its induction plus the same kinematics, forces and reductions
    assert result["momentum_speedup_over_thesis"] == pytest.approx(
        rows["whole (thesis)"]["median_s"] / rows["whole"]["median_s"], rel=1e-12)
    # round-off agreement of the fused evaluation with the NumPy reference on the same batch (momentum and thesis)
    assert result["engine_vs_reference_max_relative_difference"] < 1e-9
    for row in rows.values():
        assert row["batch"] == "6 x 40 x 8" and row["reference_batch"] == "2 x 40 x 8"
        if row["median_s"] > 0:  # the derived figures are those of the measured time and batch
            assert row["evaluations_per_s"] == pytest.approx(6 / row["median_s"], rel=1e-12)
    # The stages partition the whole run: induction = whole - (whole without induction), forces =
    # (whole without induction) - kinematics - reductions. A difference below zero (timing noise on
    # a tiny batch) is reported as 0, which can only make the sum larger than the whole; with no
    # such stage the sum is the whole to round-off. Fails if a stage stops being measured as the
    # docstring of bench.py says.
    for column in ("median_s", "reference_median_s", "plain_reference_median_s"):
        parts = [rows[s][column] for s in STAGES]
        whole = rows["whole"][column]
        assert sum(parts) >= whole * (1 - 1e-12), column
        if all(p > 0 for p in parts):
            assert sum(parts) == pytest.approx(whole, rel=1e-12), column


def test_workload_is_seeded_and_within_bounds():
    a, b = bench.workload(10), bench.workload(10)
    assert (a == b).all() and a.shape == (10, N_PARAMETERS)
    assert (a[:, I_WEAVING_SHAPE_K] > 0).all() and (a[:, I_WEAVING_SHAPE_K] <= 1).all()
