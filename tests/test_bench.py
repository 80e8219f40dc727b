"""The benchmark command runs and its engine and reference agree (speed itself is not asserted)."""
import json

from taichi_flap import bench
from taichi_flap.cli import main


def test_bench_runs_and_engine_agrees_with_reference(tmp_path, capsys, engine):
    out = tmp_path / "bench.json"
    assert main(["bench", "--particles", "6", "--span", "8", "--steps", "40", "--repeats", "1",
                 "--reference-particles", "2", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "whole" in printed and "ratio" in printed
    result = json.loads(out.read_text())
    assert [r["stage"] for r in result["rows"]] == ["kinematics", "induction", "forces+moments", "reductions", "whole"]
    # round-off agreement of the fused evaluation with the NumPy reference on the same batch
    assert result["engine_vs_reference_max_relative_difference"] < 1e-9
    for row in result["rows"]:
        assert row["batch"] == "6 x 40 x 8" and row["median_s"] >= 0


def test_workload_is_seeded_and_within_bounds():
    a, b = bench.workload(10), bench.workload(10)
    assert (a == b).all() and a.shape == (10, 14)
    assert (a[:, 11] > 0).all() and (a[:, 11] <= 1).all()
