"""The model studies (`python -m taichi_flap study ...`) on tiny grids: files, figures and key numbers."""
from dataclasses import replace
import io
import json
import math

import numpy as np
import pytest
import yaml

from taichi_flap import model, studies
from taichi_flap.case import load_case
from taichi_flap.cli import main as cli_main
from taichi_flap.runs.files import read_csv
from conftest import CASES

PNG = b"\x89PNG\r\n\x1a\n"


def tiny_copy(tmp_path, name, span=16, steps=120, **changes):
    data = yaml.safe_load((CASES / name).read_text())
    data["resolution"] = {"span_elements": span, "time_steps": steps}
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def assert_png(path):
    assert path.is_file(), path
    assert path.read_bytes()[:8] == PNG


# ---------------------------------------------------------------------------------------------
# sensitivity


def test_sensitivity_writes_ranking_csv_and_figure(tmp_path, capsys, engine):
    out = tmp_path / "sens"
    assert studies.main(["sensitivity", str(tiny_copy(tmp_path, "hawkmoth_table_4_1_V5.yaml")), "--out", str(out)]) == 0
    assert "most sensitive" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["kind"] == "study" and s["study"] == "sensitivity"
    assert "total_force_N" in s["definitions"] and "|(L/W, T/W)|" in s["definitions"]["total_force_N"]
    assert s["engine_calls"] == 1 + 9 * 4 and "separate engine call" in s["note"]
    ranking = s["ranking"]
    assert [r["rank"] for r in ranking] == list(range(1, 10))
    assert sorted(r["input"] for r in ranking) == sorted(studies.SENSITIVITY_INPUTS)
    index = [r["sensitivity_index"] for r in ranking]
    assert index == sorted(index, reverse=True)
    assert s["most_sensitive"] == [ranking[0]["input"], ranking[1]["input"]]
    assert ranking[0]["input"] == "R"  # the wing length dominates (thesis 3.4.3)
    assert sorted(s["ranking_by_force"]) == sorted(studies.SENSITIVITY_INPUTS) and s["ranking_by_force"][0] == "R"
    assert s["ranking_by_force"][-2:] != ["R"] and set(s["ranking_by_force"][-2:]) <= {"mu1", "mu2", "C_D0", "C_r"}
    # C_t is pinned at the Eq. 3-19 value of the baseline wing (Table 3-9: 1.631)
    assert s["baseline"]["inputs"]["C_t"] == pytest.approx(1.631, abs=5e-4)

    h = read_csv(out / "sensitivity.csv")
    assert len(h["input"]) == 9 * 5  # baseline row + 4 changes per input
    base = h["change_percent"] == 0
    assert np.all(h["force_change_percent"][base] == 0) and np.all(h["power_change_percent"][base] == 0)
    # the definition of F holds row by row
    weight = s["baseline"]["weight_N"]
    assert np.allclose(h["total_force_N"], weight * np.hypot(h["lift_to_weight"], h["thrust_to_weight"]), rtol=1e-12)
    # a longer wing gives more force and needs more power; a shorter one less
    r = h["input"] == "R"
    up, down = r & (h["change_percent"] == 10), r & (h["change_percent"] == -10)
    assert h["force_change_percent"][up][0] > 5 and h["power_change_percent"][up][0] > 5
    assert h["force_change_percent"][down][0] < -5 and h["power_change_percent"][down][0] < -5
    assert h["input_value"][up][0] == pytest.approx(1.1 * 0.0519)
    # the viscous torque (Eq. 3-22) enters moments and power only, never a force
    for key in ("mu1", "mu2"):
        sel = h["input"] == key
        assert np.all(h["force_change_percent"][sel] == 0.0), key
    assert_png(out / "figures" / "sensitivity.png")


def test_wing_mass_moves_force_only_with_the_printed_inertia(engine):
    """d'Alembert inertia has a zero cycle mean, so m_wing changes power but (almost) no force;
    the printed Eq. 3-15 term adds a spurious mean lift that grows with m_wing (docs/MODEL.md)."""
    case = load_case(CASES / "hawkmoth_table_4_1_V5.yaml")
    case = replace(case, resolution=model.Resolution(16, 120))
    _, rows, calls = studies.sensitivity_screening(case.with_options(wing_inertia="dalembert"), engine,
                                                   changes=(-10, 10), inputs=["m_wing"])
    assert calls == 3
    plus = rows["m_wing"][-1]
    assert plus["change_percent"] == 10
    assert abs(plus["force_change_percent"]) < 0.01
    assert abs(plus["power_change_percent"]) > 0.5
    _, rows, _ = studies.sensitivity_screening(case.with_options(wing_inertia="eq_3_15"), engine,
                                               changes=(10,), inputs=["m_wing"])
    assert rows["m_wing"][-1]["force_change_percent"] > 0.5


def test_sensitivity_reoptimise_needs_an_optimisation_case(tmp_path, capsys):
    rc = studies.main(["sensitivity", str(tiny_copy(tmp_path, "hawkmoth_table_4_1_V5.yaml")), "--reoptimise",
                       "--out", str(tmp_path / "x")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--reoptimise" in err and "optimisation case" in err and "mode: evaluate" in err
    assert not (tmp_path / "x" / "summary.json").exists()
    # and an optimisation case without --reoptimise has no kinematics to screen
    rc = studies.main(["sensitivity", str(CASES / "hawkmoth_level_V5_opt.yaml"), "--out", str(tmp_path / "y")])
    assert rc == 2 and "--reoptimise" in capsys.readouterr().err
    # an unknown input is refused before anything is optimised
    rc = studies.main(["sensitivity", str(CASES / "hawkmoth_level_V5_opt.yaml"), "--reoptimise", "--inputs", "R,span",
                       "--out", str(tmp_path / "z")])
    assert rc == 2 and "unknown input 'span'" in capsys.readouterr().err
    assert not (tmp_path / "z").exists()


def test_sensitivity_reoptimise_tiny(tmp_path, engine):
    """Re-optimisation (Figure 3-14) on a tiny swarm: one folder per optimisation, and the same seed
    makes a zero change reproduce the baseline optimum exactly."""
    path = tiny_copy(tmp_path, "hawkmoth_level_V5_opt.yaml", span=8, steps=60)
    case = load_case(path)
    out = tmp_path / "reopt"
    s = studies.run_sensitivity(case, out, engine, changes=(0, 10), reoptimise=True, reoptimise_inputs=["R"],
                                optimise_overrides={"max_iterations": 2, "particles": 8,
                                                    "search_resolution": model.Resolution(6, 40)},
                                stream=io.StringIO())
    ro = s["reoptimisation"]
    assert ro["inputs"] == ["R"] and ro["search"]["particles"] == 8 and ro["search"]["max_iterations"] == 2
    assert (out / "optimisations" / "baseline" / "summary.json").is_file()
    assert (out / "optimisations" / "R_+10pct" / "summary.json").is_file()
    zero = next(r for r in ro["runs"] if r["input_change_percent"] == 0)
    assert zero["optimum_kinematics"] == ro["baseline"]["optimum_kinematics"]
    assert all(v == 0 for v in zero["kinematics_change_percent_of_baseline"].values())
    ten = next(r for r in ro["runs"] if r["input_change_percent"] == 10)
    assert ten["input_value"] == pytest.approx(1.1 * 0.0519)
    h = read_csv(out / "reoptimisation.csv")
    free = ro["baseline"]["free_parameters"]
    assert "frequency_hz" not in free  # fixed in this case
    assert len(h["parameter"]) == 2 * (len(free) + 1)  # free parameters and P/W per run
    # the screening ran on the baseline optimum's kinematics
    assert s["kinematics"] == ro["baseline"]["optimum_kinematics"]
    assert_png(out / "figures" / "reoptimised_kinematics.png")


# ---------------------------------------------------------------------------------------------
# grid convergence


def test_observed_order_of_a_known_sequence():
    grids = [10, 20, 40]
    values = [1.0 + 3.0 / n**2 for n in grids]
    o = studies.observed_order(values, grids)
    assert o["order"] == pytest.approx(2.0, rel=1e-12) and o["monotone"] is True
    assert o["extrapolated"] == pytest.approx(1.0, rel=1e-12)
    osc = studies.observed_order([1.0, 1.1, 1.05], grids)
    assert osc["monotone"] is False and osc["order"] == pytest.approx(1.0)
    assert studies.observed_order([1.0, 1.0, 1.0], grids)["order"] is None
    assert studies.observed_order([1.0, 2.0, 3.0], [10, 20, 50])["order"] is None  # ratio not constant


def test_convergence_of_the_hover_case(tmp_path, capsys):
    out = tmp_path / "conv"
    rc = studies.main(["convergence", str(CASES / "hawkmoth_hover_sun_du.yaml"), "--span", "8,16,32,64",
                       "--steps", "60,120,240,480", "--out", str(out)])
    assert rc == 0
    assert "coarsest grid" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["finest_grid"]["span_elements"] == 64 and s["finest_grid"]["time_steps"] == 480
    for sweep in ("span_sweep", "time_sweep"):
        ln, pn = s[sweep]["lift_normalised"], s[sweep]["power_normalised"]
        assert ln[-1] == 1.0 and pn[-1] == 1.0  # the finest grid normalises to exactly 1
        # tear-drop hover (no induction: planar stroke): the error falls monotonically with refinement
        for series in (ln, pn):
            err = np.abs(np.array(series) - 1.0)
            assert np.all(np.diff(err[:-1]) < 0), (sweep, series)
    orders = s["observed_order"]
    for sweep in ("span_elements", "time_steps"):
        for q in ("lift_to_weight", "power_to_weight"):
            o = orders[sweep][q]
            assert o["grids"] == ([16, 32, 64] if sweep == "span_elements" else [120, 240, 480])
            assert o["order"] is not None and o["monotone"] is True
    # midpoint rule on the tear-drop's square-root tip: order about 1.5 in the span elements
    for q in ("lift_to_weight", "power_to_weight"):
        assert 1.2 < orders["span_elements"][q]["order"] < 2.2
    # second-order finite differences in time for the lift (|P| has kinks: pre-asymptotic on these grids)
    assert 1.5 < orders["time_steps"]["lift_to_weight"]["order"] < 2.5
    c = s["coarsest_grid_within_tolerance"]
    assert c is not None and c["max_deviation_percent"] <= 0.5
    h = read_csv(out / "convergence.csv")
    assert len(h["sweep"]) == 4 + 4 + 16 + 1
    cand = h["sweep"] == "candidate"
    finer = cand & (h["span_elements"] >= c["span_elements"]) & (h["time_steps"] >= c["time_steps"])
    assert np.all(h["within_tolerance"][finer] == 1)
    cheaper = cand & (h["span_elements"] * h["time_steps"] < c["span_elements"] * c["time_steps"])
    # every cheaper candidate fails, or has a finer neighbour that fails
    for ns, nt in zip(h["span_elements"][cheaper], h["time_steps"][cheaper]):
        dominated = cand & (h["span_elements"] >= ns) & (h["time_steps"] >= nt)
        assert np.any(h["within_tolerance"][dominated] == 0)
    assert_png(out / "figures" / "grid_convergence.png")
    assert_png(out / "figures" / "grid_candidates.png")


def test_convergence_rejects_a_single_grid(tmp_path, capsys):
    rc = studies.main(["convergence", str(CASES / "hawkmoth_hover_sun_du.yaml"), "--span", "8", "--steps", "60,120",
                       "--out", str(tmp_path / "c"), "--no-figures"])
    assert rc == 2 and "two span-element counts" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# plunge


def test_plunge_case_is_an_evaluation_case(tmp_path):
    path = tiny_copy(tmp_path, "ol_plunge.yaml", span=20, steps=200)
    case = load_case(path)
    assert case.mode == "evaluate" and case.flight.speed > 0
    wing = case.insect.wing
    c = wing.mean_chord
    assert np.allclose(model.chord(wing, np.linspace(0.01, 0.99, 7) * wing.span), c)  # rectangular
    f, U = case.parameters[0], case.flight.speed
    assert math.pi * f * c / U == pytest.approx(0.25, rel=1e-5)  # reduced frequency
    assert U * c / studies.AIR_KINEMATIC_VISCOSITY == pytest.approx(6e4, rel=1e-4)  # Reynolds number
    # the 75 % station plunges by 0.5 chord: Strouhal number 2 f h0 / U = k / pi = 0.08
    h0 = 0.75 * wing.span * math.sin(case.parameters[2])
    assert h0 / c == pytest.approx(0.5, rel=1e-5)
    assert 2 * f * h0 / U == pytest.approx(0.0796, abs=1e-4)
    # the body mass makes L/W the lift coefficient on U and the pair's area
    q = 0.5 * model.AIR_DENSITY * U**2
    assert case.insect.body_mass * model.GRAVITY == pytest.approx(q * 2 * model.wing_area(wing), rel=1e-6)
    assert cli_main([str(path), "--out", str(tmp_path / "eval"), "--no-figures"]) == 0


def test_plunge_study(tmp_path, capsys):
    path = tiny_copy(tmp_path, "ol_plunge.yaml", span=20, steps=200)
    out = tmp_path / "plunge"
    assert studies.main(["plunge", str(path), "--out", str(out)]) == 0
    assert "peak C_L" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    p = s["parameters"]
    assert p["reduced_frequency_k"] == pytest.approx(0.25, rel=1e-5)
    assert p["lift_coefficient_per_lift_to_weight"] == pytest.approx(1.0, rel=1e-6)
    # the station of the history is the element at floor(0.75 n) (r/R = 0.775 for 20 elements)
    assert p["plunge_amplitude_75_over_chord"] == pytest.approx(0.5 * p["station_fraction_of_span"] / 0.75, rel=1e-3)
    on, off = s["with_induced_flow"], s["without_induced_flow"]
    for fig in (on, off):  # the plunge's lift changes sign over the cycle, and its mean is up
        assert fig["lift_changes_sign"] and fig["min_lift_coefficient"] < 0 < fig["peak_lift_coefficient"]
        assert fig["mean_lift_coefficient"] > 0
        assert 0.0 < fig["peak_at_cycle_fraction"] < 0.5  # the peak in the downstroke
    assert on["peak_lift_coefficient"] < off["peak_lift_coefficient"]  # induction lowers the peak
    assert "not bundled" in s["experiment"]
    h = read_csv(out / "plunge.csv")
    assert len(h["cycle_fraction"]) == 200
    # the C_L history (per-step channels of evaluate_swarm) and the summary's cycle mean (reduce_cycle, another
    # kernel) take different paths: the trapezoidal mean (docs/MODEL.md section 11) of each CSV column must give
    # the summary's mean of the same run; rel 1e-12: two summation orders of 200 terms differ by round-off only
    def cycle_mean(y):
        return (np.sum(y) - 0.5 * (y[0] + y[-1])) / (len(y) - 1)

    assert cycle_mean(h["lift_coefficient"]) == pytest.approx(on["mean_lift_coefficient"], rel=1e-12)
    assert cycle_mean(h["lift_coefficient_no_induction"]) == pytest.approx(off["mean_lift_coefficient"], rel=1e-12)
    assert on["mean_lift_coefficient"] != pytest.approx(off["mean_lift_coefficient"], rel=1e-3)  # columns differ
    # without induction the angle of attack is the pitch 8 deg plus the plunge angle atan(h' / U)
    case = load_case(path)
    w_max = p["station_radius_m"] * case.parameters[2] * 2 * math.pi * p["frequency_hz"]
    plunge = math.degrees(math.atan(w_max / p["free_stream_m_s"]))
    assert h["alpha_75_no_induction_deg"].max() == pytest.approx(8.0 + plunge, abs=0.05)
    assert h["alpha_75_no_induction_deg"].min() == pytest.approx(8.0 - plunge, abs=0.05)
    assert h["alpha_75_deg"].max() < h["alpha_75_no_induction_deg"].max()  # induction lowers alpha
    assert h["plunge_75_over_chord"][0] == pytest.approx(h["plunge_75_over_chord"].max())  # starts at the top
    assert_png(out / "figures" / "plunge_lift.png")
    assert_png(out / "figures" / "plunge_induced_flow.png")


def test_plunge_needs_a_free_stream(tmp_path, capsys):
    rc = studies.main(["plunge", str(CASES / "hawkmoth_hover_sun_du.yaml"), "--out", str(tmp_path / "p")])
    assert rc == 2 and "speed" in capsys.readouterr().err
