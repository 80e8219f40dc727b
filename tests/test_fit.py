"""`fit`: the 14-parameter and Fourier fits of measured angles (taichi_flap/tools/fit.py).

Validation target: ../shared/validation/wang_russell_2007/fit_14_parameters.json (the project's
earlier 14-parameter fit of Wang & Russell 2007's dragonfly, RMS 3.1 / 1.5 / 3.3 deg fore,
4.7 / 1.2 / 9.7 deg hind). That fit was made to the harmonic series of
jpecquet/dragonfly-flight-control (2 harmonics for the stroke, 5 for the deviation, 4 for the
rotation, fitted to the wingbeat average), whose stroke angle was unprojected with the coning
its case had then (8 deg fore, 2 deg hind, commit 38b7d4f; the deviation uses 10 / -5 deg).
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from taichi_flap.tools import fit as F
from taichi_flap.model.kinematic_forms import ANGLES, thesis_angles_deg

WR = Path("/work/shared/validation/wang_russell_2007")
if not WR.is_dir():
    WR = Path(__file__).resolve().parents[2] / "shared" / "validation" / "wang_russell_2007"
needs_wr = pytest.mark.skipif(not (WR / "kinematics.csv").is_file(), reason="shared validation data not present")
WR_HARMONICS = {"weaving": 2, "flapping": 5, "pitching": 4}
WINGS = (("fore", 46.0, 10.0, 8.0), ("hind", 43.0, -5.0, 2.0))  # span mm, coning, the peer's stroke coning


def wr_fit(wing, stroke_coning, harmonics=WR_HARMONICS):
    d = np.genfromtxt(WR / "kinematics.csv", delimiter=",", names=True)
    _, span, cone, _ = [w for w in WINGS if w[0] == wing][0]
    angles = F.angles_from_station_positions(d[f"s_mm_{wing}"], d[f"d_mm_{wing}"], d[f"beta_deg_{wing}"],
                                             2 * span / 3, cone, stroke_coning, pitch_offset_deg=180, pitch_sign=-1)
    return F.fit_wing(wing, d["t"], angles, harmonics)


@needs_wr
@pytest.mark.parametrize("wing", ["fore", "hind"])
def test_fit_reproduces_the_shared_14_parameter_fit(wing):
    """RMS and max of the 14-parameter form against the harmonic series, to 2e-3 deg (the
    optimum is flat in K near 0: K 1e-4 here, 0.008 there, which moves the angles < 1e-3 deg)."""
    ref = json.loads((WR / "fit_14_parameters.json").read_text())[f"{wing}_left"]
    fit = wr_fit(wing, [w for w in WINGS if w[0] == wing][0][3])
    err = fit.errors["parameters_14"]["fourier"]
    for angle, sym in zip(ANGLES, ("phi", "theta", "eta")):
        for m in ("rms", "max"):
            assert err[angle][m] == pytest.approx(ref["fit_error_deg"][sym][m], abs=2e-3), (angle, m)
    for key, value in ref["kinematics"].items():
        if key in fit.parameters_14 and key != "weaving_shape_K":
            assert fit.parameters_14[key] == pytest.approx(value, abs=2e-3), key


@needs_wr
def test_four_harmonic_rotation_follows_the_hindwing():
    """With the consistent coning (10 / -5 deg for both angles) and 4 harmonics: the hindwing
    rotation's error against the wingbeat average drops below 3 deg (2.27), where the 14-parameter
    form stays near 10 deg (the second harmonic of 14 deg it cannot follow)."""
    fit = wr_fit("hind", None, 4)
    assert fit.errors["fourier"]["wingbeat_average"]["pitching"]["rms"] < 3.0
    assert fit.errors["parameters_14"]["wingbeat_average"]["pitching"]["rms"] > 9.0
    # the scatter between cycles (about 7 deg) stays in the error against the data points
    assert fit.errors["fourier"]["data"]["pitching"]["rms"] > 6.0


def test_fit_recovers_known_kinematics():
    """Angles made by the 14-parameter form are recovered (errors < 1e-6 deg)."""
    truth = {"weaving_amplitude_deg": 55.0, "weaving_offset_deg": 5.0, "weaving_phase_deg": 80.0,
             "weaving_shape_K": 0.6, "flapping_amplitude_deg": 6.0, "flapping_offset_deg": 3.0,
             "flapping_phase_deg": -40.0, "flapping_multiplier_N": 2, "pitching_amplitude_deg": 40.0,
             "pitching_offset_deg": 90.0, "pitching_phase_deg": 10.0, "pitching_shape_C_eta": 2.5}
    phase = np.arange(400) / 200  # two cycles
    angles = dict(zip(ANGLES, thesis_angles_deg(truth, phase)))
    fit = F.fit_wing("wing", phase, angles, 40)  # enough harmonics that the series is the motion
    for a in ANGLES:
        assert fit.errors["parameters_14"]["data"][a]["rms"] < 1e-6, a
    for k, v in truth.items():
        assert fit.parameters_14[k] == pytest.approx(v, abs=1e-5), k


@needs_wr
def test_fit_command_writes_a_snippet(tmp_path, capsys):
    out = tmp_path / "snippet.yaml"
    rc = F.main([str(WR / "kinematics.csv"), "--time-unit", "cycles", "--frequency-hz", "33.4",
                 "--station-positions", "--span-mm", "46,43", "--coning-deg", "10,-5", "--pitch-offset-deg", "180",
                 "--pitch-sign", "-1", "--stroke-plane-deg", "53,44", "--harmonics", "4", "--out", str(out),
                 "--json", str(tmp_path / "fit.json")])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "parameters_14" in printed and "wingbeat_average" in printed
    snippet = yaml.safe_load(out.read_text())["kinematics"]
    assert set(snippet) == {"forewing", "hindwing"}
    fore = snippet["forewing"]
    assert fore["form"] == "fourier" and fore["stroke_plane_angle_deg"] == 53
    assert len(fore["pitching_angle_deg"]["amplitude"]) == 4
    data = json.loads((tmp_path / "fit.json").read_text())
    assert data["hindwing"]["parameters_14"]["flapping_multiplier_N"] in (1, 2)


def test_fit_command_reads_angle_columns(tmp_path, capsys):
    t = np.arange(60) / 1500.0  # 25 Hz, 1.5 cycles
    w = 2 * math.pi * 25 * t
    rows = ["t,stroke_deg,deviation_deg,rotation_deg"] + [
        f"{ti},{60 * math.cos(wi)},{5 * math.sin(2 * wi)},{90 + 40 * math.sin(wi + 0.3)}" for ti, wi in zip(t, w)]
    csv = tmp_path / "angles.csv"
    csv.write_text("\n".join(rows) + "\n")
    out = tmp_path / "k.yaml"
    assert F.main([str(csv), "--frequency-hz", "25", "--harmonics", "2", "--out", str(out)]) == 0
    snippet = yaml.safe_load(out.read_text())["kinematics"]
    assert snippet["form"] == "fourier"
    assert snippet["weaving_angle_deg"]["amplitude"][0] == pytest.approx(60, abs=1e-4)
    assert snippet["flapping_angle_deg"]["amplitude"][1] == pytest.approx(5, abs=1e-4)
    # the phases of X_k cos(2 pi k f t + delta_k), deg: 60 cos(w t) has 0, 5 sin(2 w t) = 5 cos(2 w t - 90 deg)
    # has -90, 40 sin(w t + 0.3) = 40 cos(w t + 0.3 - 90 deg) has 17.19 - 90; a mirrored phase (+90,
    # +72.8) fails here; the fitted values agree to round-off (1e-4 deg for the 5-decimal snippet)
    assert snippet["weaving_angle_deg"]["phase"][0] == pytest.approx(0.0, abs=1e-4)
    assert snippet["flapping_angle_deg"]["phase"][1] == pytest.approx(-90.0, abs=1e-4)
    assert snippet["pitching_angle_deg"]["phase"][0] == pytest.approx(math.degrees(0.3) - 90.0, abs=1e-4)
    assert snippet["pitching_angle_deg"]["mean"] == pytest.approx(90.0, abs=1e-4)
    with pytest.raises(ValueError, match="unknown angle"):
        F._harmonics("wing=2")
