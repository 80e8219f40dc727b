"""Shared fixtures. Taichi is initialised once per test session (ti.init is process-global)."""
import math
from pathlib import Path

import numpy as np
import pytest

from taichi_flap import model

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
    x = np.array(TABLE_4_1[speed], dtype=float)
    x[1:11] *= DEG
    return x


HAWKMOTH = model.Insect(body_mass=1648e-6, wing=model.Wing(span=0.0519, mean_chord=0.01826, mass=47e-6))


def random_kinematics(rng, n, forward=False):
    """Random valid parameter sets within the Table 3-7 ranges (hover or forward-flight beta)."""
    x = np.empty((n, model.N_PARAMETERS))
    x[:, 0] = rng.uniform(20.0, 30.0, n)
    x[:, 1] = rng.uniform(40.0, 53.0, n) * DEG if forward else rng.uniform(13.2, 17.9, n) * DEG
    x[:, 2] = rng.uniform(49.0, 62.0, n) * DEG
    x[:, 3] = rng.uniform(1.0, 20.0, n) * DEG
    x[:, 4] = rng.uniform(1.0, 90.0, n) * DEG
    x[:, 5] = rng.uniform(-30.0, 30.0, n) * DEG
    x[:, 6] = rng.uniform(-30.0, 30.0, n) * DEG
    x[:, 7] = rng.uniform(-90.0, 90.0, n) * DEG
    x[:, 8] = 90.0 * DEG
    x[:, 9] = rng.uniform(-180.0, 180.0, n) * DEG
    x[:, 10] = rng.uniform(-180.0, 180.0, n) * DEG
    x[:, 11] = rng.uniform(0.01, 0.95, n)
    x[:, 12] = rng.integers(1, 3, n)
    x[:, 13] = rng.uniform(0.01, 5.0, n)
    return x


@pytest.fixture(scope="session")
def engine():
    from taichi_flap.engine import Engine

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
        x = np.empty((n, model.N_PARAMETERS))
        x[:, 0] = rng.uniform(30.0, 45.0, n)
        x[:, 1] = rng.uniform(5.0, 30.0, n) * DEG
        x[:, 2] = rng.uniform(30.0, 60.0, n) * DEG
        x[:, 3] = rng.uniform(1.0, 20.0, n) * DEG
        x[:, 4] = rng.uniform(1.0, 90.0, n) * DEG
        x[:, 5] = rng.uniform(-30.0, 30.0, n) * DEG
        x[:, 6] = rng.uniform(*theta0, n) * DEG
        x[:, 7] = rng.uniform(-90.0, 90.0, n) * DEG
        x[:, 8:11] = rng.uniform(-180.0, 180.0, (n, 3)) * DEG
        x[:, 11] = rng.uniform(0.01, 0.95, n)
        x[:, 12] = rng.integers(1, 3, n)
        x[:, 13] = rng.uniform(0.01, 5.0, n)
        out.append(x)
    out[1][:, 0] = out[0][:, 0]  # one flapping frequency for both pairs (docs/MODEL.md section 12)
    return np.hstack(out)
