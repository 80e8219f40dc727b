"""The evaluation command end to end: run folder contents, summary keys, figures, validate."""
import json

import numpy as np
import yaml

from taichi_flap.cli import main
from taichi_flap.runs.files import read_csv
from conftest import CASES


def small_case(tmp_path, name="hawkmoth_table_4_1_V5.yaml"):
    data = yaml.safe_load((CASES / name).read_text())
    data["resolution"] = {"span_elements": 16, "time_steps": 120}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_evaluate_case_writes_run_folder(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([str(small_case(tmp_path)), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "L/W" in printed and "P/W" in printed
    s = json.loads((out / "summary.json").read_text())
    for key in ("lift_to_weight", "thrust_to_weight", "mean_lift_coefficient", "mean_drag_coefficient",
                "induced_flow", "induction", "settings", "version", "kinematics", "without_induced_flow",
                "shape_comparison"):
        assert key in s, key
    assert set(s["power_to_weight_W_per_kg"]) == {"aero", "inertial", "total", "total_zero_elastic_storage",
                                                  "total_perfect_elastic_storage"}
    p = s["power_to_weight_W_per_kg"]
    assert abs(p["aero"] + p["inertial"] - p["total"]) < 1e-12
    assert p["total_perfect_elastic_storage"] <= p["total_zero_elastic_storage"] <= p["total"]
    assert set(s["induction"]) >= {"mean_iterations", "not_converged_fraction", "limited_fraction"}
    assert s["settings"]["resolution"] == {"span_elements": 16, "time_steps": 120}
    assert s["settings"]["model"]["frame_order"] == "eq_3_21"
    assert s["kinematics"]["frequency_hz"] == 24.8
    h = read_csv(out / "time_history.csv")
    assert len(h["time_s"]) == 120
    assert np.isclose(np.mean(h["lift_to_weight"][1:-1]), s["lift_to_weight"], rtol=0.05)
    assert np.allclose(h["tip_x_over_R"] ** 2 + h["tip_y_over_R"] ** 2 + h["tip_z_over_R"] ** 2, 1.0)
    for fig in ("forces", "power", "angle_of_attack", "chord_sticks", "induction", "angles"):
        png = out / "figures" / f"{fig}.png"
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_validate_quick_prints_the_comparison(capsys):
    assert main(["validate", "--quick"]) == 0  # every row holds what it claims
    out = capsys.readouterr().out
    assert "Table 3-6: L/W" in out and "Table 4-3: V=3 m/s" in out and "Table 4-4" in out
    header = next(line for line in out.splitlines() if line.startswith("quantity"))
    assert "thesis" in header and "status" in header
    assert "reproduced" in out and "within tolerance" in out and "not reproduced" in out


def test_validate_fails_when_a_claimed_row_drifts(tmp_path, capsys, monkeypatch):
    from taichi_flap.tools import thesis_comparison as validation

    monkeypatch.setattr(validation, "TABLE_3_9_CT", 1.70)  # C_t claims "reproduced"; ours is 1.6308
    f = tmp_path / "v.json"
    assert main(["validate", "--quick", "--json", str(f)]) == 1
    assert "Table 3-9" in capsys.readouterr().err
    import json

    data = json.loads(f.read_text())
    assert data["resolution"] == {"span_elements": 20, "time_steps": 200}
    row = data["rows"][0]
    assert {"table", "case", "speed_m_s", "shape", "induced_flow", "quantity", "thesis", "ours", "claim",
            "status", "tolerance_percent"} <= set(row)
    assert (row["table"], row["claim"], row["status"], row["ok"]) == ("Table 3-9", "reproduced", "not reproduced", False)
    sun_du = [r for r in data["rows"] if r["table"] == "Table 3-6" and r["quantity"] == "L/W"][0]
    assert sun_du["status"] == "within tolerance" and sun_du["tolerance_percent"] == 6.0  # 5 % + 1 % (quick)
