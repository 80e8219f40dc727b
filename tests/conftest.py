"""Shared fixtures. Taichi is initialised once per test session (ti.init is process-global)."""
import math
from pathlib import Path

import numpy as np
import pytest

from taichi_flap import model
from taichi_flap.model import parameters

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"
DEG = math.pi / 180.0

# Table 4-1 (f, beta, phi_m, theta_m, eta_m, phi_0, theta_0, eta_0, Phi_phi, Phi_theta, Phi_eta, K, N, C_eta)
TABLE_4_1 = {
    0: [26.3, 14.13, 61.02, 2.23, 57.20, -23.59, 18.41, 90, 90, 70.36, 180, 0.78, 2, 2.15],
    3: [25.0, 41.59, 52.69, 3.42, 43.37, 7.40, -6.53, 57.35, 90, 179.62, -81.98, 0.35, 2, 0.35],
    4: [22.9, 52.19, 50.53, 10.0, 21.76, 19.25, -17.77, 69.77, 90, 124.87, -122.94, 0.39, 2, 0.36],
    5: [24.8, 49.62, 49.78, 7.46, 14.65, 4.53, 0.20, 65.56, 90, -106.60, -147.28, 0.20, 2, 0.73],
}


def table_4_1(speed):
    return np.array(parameters.to_si(TABLE_4_1[speed]))


HAWKMOTH = model.Insect(body_mass=1648e-6, wing=model.Wing(span=0.0519, mean_chord=0.01826, mass=47e-6))


def _draw(rng, n, ranges):
    """Parameter sets (n, 14) in SI: each parameter uniform in its (lower, upper) case-unit range,
    drawn in the declared order; N drawn from {1, 2}; a single number is a fixed value."""
    x = np.empty((n, parameters.N_PARAMETERS))
    for p in parameters.PARAMETERS:
        spec = ranges[p.key]
        if p.integer:
            x[:, p.index] = rng.integers(1, 3, n)
        elif np.isscalar(spec):
            x[:, p.index] = spec * p.si_factor
        else:
            x[:, p.index] = rng.uniform(*spec, n) * p.si_factor
    return x


def random_kinematics(rng, n, forward=False):
    """Random valid parameter sets within the Table 3-7 ranges (hover or forward-flight beta)."""
    return _draw(rng, n, {
        "frequency_hz": (20.0, 30.0), "stroke_plane_angle_deg": (40.0, 53.0) if forward else (13.2, 17.9),
        "weaving_amplitude_deg": (49.0, 62.0), "flapping_amplitude_deg": (1.0, 20.0),
        "pitching_amplitude_deg": (1.0, 90.0), "weaving_offset_deg": (-30.0, 30.0),
        "flapping_offset_deg": (-30.0, 30.0), "pitching_offset_deg": (-90.0, 90.0), "weaving_phase_deg": 90.0,
        "flapping_phase_deg": (-180.0, 180.0), "pitching_phase_deg": (-180.0, 180.0),
        "weaving_shape_K": (0.01, 0.95), "flapping_multiplier_N": None, "pitching_shape_C_eta": (0.01, 5.0)})


@pytest.fixture(scope="session")
def engine():
    from taichi_flap.engine.taichi_engine import Engine

    return Engine(arch="cpu", precision="f64")


@pytest.fixture(scope="session")
def hawkmoth():
    return HAWKMOTH


DRAGONFLY = model.Insect(  # Table 5-2, Table 3-4
    body_mass=121.9e-6,
    wing=model.Wing(span=27.85e-3, mean_chord=5.88e-3, mass=1.219e-6, drag_coefficient_0=0.12,
                    drag_coefficient_90=2.71),
    hindwing=model.Wing(span=26.90e-3, mean_chord=7.68e-3, mass=1.219e-6, drag_coefficient_0=0.14,
                        drag_coefficient_90=2.85),
)


def random_dragonfly_kinematics(rng, n):
    """Random valid fore- and hindwing parameter sets within the Table 3-8 ranges (28 columns)."""
    out = []
    for theta0 in ((5.0, 30.0), (-30.0, -5.0)):
        out.append(_draw(rng, n, {
            "frequency_hz": (30.0, 45.0), "stroke_plane_angle_deg": (5.0, 30.0),
            "weaving_amplitude_deg": (30.0, 60.0), "flapping_amplitude_deg": (1.0, 20.0),
            "pitching_amplitude_deg": (1.0, 90.0), "weaving_offset_deg": (-30.0, 30.0),
            "flapping_offset_deg": theta0, "pitching_offset_deg": (-90.0, 90.0),
            "weaving_phase_deg": (-180.0, 180.0), "flapping_phase_deg": (-180.0, 180.0),
            "pitching_phase_deg": (-180.0, 180.0), "weaving_shape_K": (0.01, 0.95),
            "flapping_multiplier_N": None, "pitching_shape_C_eta": (0.01, 5.0)}))
    out[1][:, parameters.I_FREQUENCY] = out[0][:, parameters.I_FREQUENCY]  # one flapping frequency for both pairs (docs/MODEL.md section 12)
    return np.hstack(out)


# -- tiny run folders shared by the figure and output tests (one set per test session) -------------

TINY = {"span_elements": 8, "time_steps": 60}


def tiny_case(tmp, name, new, optimise=None, sweep=None):
    """A bundled case on a tiny grid (and a tiny search), written to tmp/new.yaml."""
    import yaml

    data = yaml.safe_load((CASES / name).read_text())
    data["name"] = new
    data["resolution"] = dict(TINY)
    if optimise is not None:
        data["optimise"].update(optimise, search_resolution={"span_elements": 4, "time_steps": 40})
    if sweep is not None:
        data["sweep"] = sweep
    path = tmp / f"{new}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    """{name: run folder}: evaluations and optimisations of one and two pairs, and a sweep, written
    by the CLI without figures on tiny grids."""
    from taichi_flap.cli import main

    tmp = tmp_path_factory.mktemp("runs")
    small = {"particles": 8, "max_iterations": 3, "checkpoint_every": 1}
    cases = {
        "eval_1": tiny_case(tmp, "hawkmoth_table_4_1_V3.yaml", "eval_1"),
        "opt_1": tiny_case(tmp, "hawkmoth_hover_opt.yaml", "opt_1", small),
        "opt_2": tiny_case(tmp, "dragonfly_accel.yaml", "opt_2", small),
        "sweep_2": tiny_case(tmp, "dragonfly_level_sweep.yaml", "sweep_2", {**small, "max_iterations": 2},
                             sweep={"speed_m_s": [0.5, 1.0]}),
    }
    out = {}
    for name, case in cases.items():
        out[name] = tmp / "runs" / name
        assert main([str(case), "--out", str(out[name]), "--no-figures"]) == 0
    out["eval_2"] = out["opt_2"] / "optimum"  # the optimum of a two-pair run is an evaluation folder
    return out
