"""Case files: the forms of the kinematics, the field's aliases and defaults, library insects,
all errors at once with did-you-mean (taichi_flap/case/kinematics.py, load.py)."""
import math

import numpy as np
import pytest
import yaml

from taichi_flap.case import CaseError, CaseErrors, load_case
from taichi_flap.model.kinematic_forms import fourier_series
from taichi_flap.model.parameters import DEG

KINEMATICS_14 = {"frequency_hz": 26.3, "stroke_plane_angle_deg": 0.0, "weaving_amplitude_deg": 60.5,
                 "flapping_amplitude_deg": 0.0, "pitching_amplitude_deg": 32.0, "weaving_phase_deg": 90.0,
                 "weaving_shape_K": 0.01, "flapping_multiplier_N": 1, "pitching_shape_C_eta": 4.5}


def write(tmp_path, kinematics, insect="hawkmoth", **extra):
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump({"name": "c", "insect": insect, "kinematics": kinematics, **extra}))
    return path


def test_offsets_and_phases_default_to_zero(tmp_path):
    case = load_case(write(tmp_path, KINEMATICS_14))
    full = dict(KINEMATICS_14, weaving_offset_deg=0.0, flapping_offset_deg=0.0, pitching_offset_deg=0.0,
                flapping_phase_deg=0.0, pitching_phase_deg=0.0)
    assert np.array_equal(case.parameters, load_case(write(tmp_path, full)).parameters)


def test_field_aliases_are_peak_to_peak(tmp_path):
    k = {key: v for key, v in KINEMATICS_14.items() if key != "weaving_amplitude_deg"}
    case = load_case(write(tmp_path, dict(k, stroke_amplitude_deg=121.0, wingbeat_frequency_hz=25.0)
                           | {"frequency_hz": None}))
    assert case.parameters[2] == pytest.approx(60.5 * DEG) and case.parameters[0] == 25.0
    with pytest.raises(CaseError, match="second time"):
        load_case(write(tmp_path, dict(KINEMATICS_14, stroke_amplitude_deg=121.0)))


def test_a_range_error_explains_the_semi_amplitude(tmp_path):
    with pytest.raises(CaseError) as err:
        load_case(write(tmp_path, dict(KINEMATICS_14, weaving_amplitude_deg=116.0)))
    msg = str(err.value)
    assert "must be in [0, 90], got 116.0" in msg and "semi-amplitude" in msg
    assert "weaving_amplitude_deg: 58" in msg and "stroke_amplitude_deg: 116.0" in msg


def test_all_errors_at_once_with_did_you_mean(tmp_path):
    insect = {"body_mass_mg": 100.0, "wing": {"span_mm": 10.0, "mean_chord_mm": 3.0, "mas_mg": 1.0}}
    k = {key: v for key, v in KINEMATICS_14.items() if key not in ("frequency_hz", "pitching_shape_C_eta")}
    k["weaving_amplitud_deg"] = k.pop("weaving_amplitude_deg")
    with pytest.raises(CaseErrors) as err:
        load_case(write(tmp_path, k, insect=insect, resolutin={"time_steps": 10}))
    msg = str(err.value)
    for part in ("did you mean 'mass_mg'", "insect.wing.mass_mg': missing", "did you mean 'weaving_amplitude_deg'",
                 "kinematics.frequency_hz': missing", "kinematics.pitching_shape_C_eta': missing",
                 "did you mean 'resolution'"):
        assert part in msg, part
    assert len(err.value.errors) >= 6


def test_fourier_form_amplitude_phase_equals_cos_sin(tmp_path):
    amp_phase = {"form": "fourier", "frequency_hz": 33.4, "stroke_plane_angle_deg": 53.0,
                 "stroke_angle_deg": {"mean": 0.3, "amplitude": [40.0, 4.0], "phase": [-69.0, -90.0]},
                 "rotation_angle_deg": {"mean": 124.0, "amplitude": [43.0], "phase": [13.0]}}
    a = load_case(write(tmp_path, amp_phase))
    assert a.layouts[0].form == "fourier" and a.layouts[0].harmonics == (2, 0, 1)
    X, d = np.array([40.0, 4.0]), np.radians([-69.0, -90.0])
    cos_sin = dict(amp_phase, stroke_angle_deg={"mean": 0.3, "cos": (X * np.cos(d)).tolist(),
                                                "sin": (-X * np.sin(d)).tolist()},
                   rotation_angle_deg={"mean": 124.0, "cos": [43 * math.cos(math.radians(13))],
                                       "sin": [-43 * math.sin(math.radians(13))]})
    b = load_case(write(tmp_path, cos_sin))
    assert np.allclose(a.parameters, b.parameters, rtol=0, atol=1e-15)
    # the deviation angle without a block stays 0; the mean of the rotation is 124 deg
    assert a.parameters[a.layouts[0].series_offsets()[1]] == 0.0
    assert a.parameters[a.layouts[0].series_offsets()[2]] == pytest.approx(124 * DEG)


def test_time_series_interpolates_the_table_periodically(tmp_path):
    """A table sampled from a 2-harmonic motion: the case's series is that motion (to 1e-12 rad)."""
    s = np.arange(24) / 24
    stroke = 50 * np.cos(2 * np.pi * s) + 5 * np.sin(4 * np.pi * s)
    dev = 3 * np.sin(2 * np.pi * s)
    rot = 90 + 40 * np.sin(2 * np.pi * s + 0.4)
    csv = tmp_path / "angles.csv"
    csv.write_text("t_over_T,stroke_deg,deviation_deg,rotation_deg\n"
                   + "".join(f"{a},{b},{c},{d}\n" for a, b, c, d in zip(s, stroke, dev, rot)))
    case = load_case(write(tmp_path, {"form": "time_series", "table": "angles.csv", "frequency_hz": 25.0,
                                      "stroke_plane_angle_deg": 10.0}))
    layout = case.layouts[0]
    assert layout.form == "time_series" and layout.harmonics == (12, 12, 12)
    off = layout.series_offsets()[0]
    t = np.linspace(0, 0.04, 7)
    x, dx, _ = fourier_series(case.parameters[None, off:off + 25], [25.0], t[None])
    w = 2 * np.pi * 25
    assert np.allclose(x[0], np.radians(50 * np.cos(w * t) + 5 * np.sin(2 * w * t)), atol=1e-12)
    assert np.allclose(dx[0], np.radians(-50 * w * np.sin(w * t) + 10 * w * np.cos(2 * w * t)), rtol=1e-9, atol=1e-9)
    inline = {"t_over_T": s.tolist(), "stroke_deg": stroke.tolist(), "deviation_deg": dev.tolist(),
              "rotation_deg": rot.tolist()}
    case2 = load_case(write(tmp_path, {"form": "time_series", "table": inline, "frequency_hz": 25.0,
                                       "stroke_plane_angle_deg": 10.0}))
    assert np.array_equal(case.parameters, case2.parameters)
    with pytest.raises(CaseError, match="needs the frequency"):
        load_case(write(tmp_path, {"form": "time_series", "table": inline, "stroke_plane_angle_deg": 10.0}))


def test_library_insect_with_overrides_and_notices(tmp_path):
    case = load_case(write(tmp_path, KINEMATICS_14, insect={"base": "fruit_fly", "body_mass_mg": 1.2}))
    assert case.insect.body_mass == pytest.approx(1.2e-6) and case.insect.wing.span == pytest.approx(2.41e-3)
    assert any("wing.mass_mg" in n and "borrowed" in n for n in case.notices)
    plain = {"body_mass_mg": 175.0, "wing": {"span_mm": 13.2, "mean_chord_mm": 4.0, "mass_mg": 0.5}}
    case = load_case(write(tmp_path, KINEMATICS_14, insect=plain))
    assert any("drag_coefficient_0 not given" in n and "hawk moth" in n for n in case.notices)
    with pytest.raises(CaseError, match="did you mean 'fruit_fly'"):
        load_case(write(tmp_path, KINEMATICS_14, insect="fruitfly"))


def test_fourier_optimisation_bounds_per_coefficient(tmp_path):
    from taichi_flap.drivers.optimisation import ParameterSpace

    params = {"form": "fourier", "frequency_hz": [20.0, 30.0], "stroke_plane_angle_deg": 0.0,
              "weaving_angle_deg": {"mean": 0.0, "amplitude": [[40.0, 70.0], 2.0], "phase": [90.0, [-180.0, 180.0]]},
              "pitching_angle_deg": {"amplitude": [[10.0, 60.0]], "phase": [0.0]}}
    path = tmp_path / "opt.yaml"
    path.write_text(yaml.safe_dump({"name": "o", "mode": "hover", "insect": "hawkmoth",
                                    "optimise": {"parameters": params}}))
    case = load_case(path)
    assert set(case.optimise.bounds) == {"frequency_hz", "weaving_amplitude_1_deg", "weaving_phase_2_deg",
                                         "pitching_amplitude_1_deg"}
    space = ParameterSpace(case.optimise, 1, case.layouts)
    x = space.to_si(np.array([[25.0, 50.0, 30.0, 20.0]]))[0]
    off = case.layouts[0].series_offsets()
    assert x[0] == 25.0
    assert x[off[0] + 1] == pytest.approx(50 * DEG * math.cos(math.pi / 2), abs=1e-15)  # a_1 = X cos(delta)
    assert x[off[0] + 2] == pytest.approx(-50 * DEG)  # b_1 = -X sin(delta)
    assert x[off[2] + 1] == pytest.approx(20 * DEG)
