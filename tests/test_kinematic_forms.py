"""The Fourier-series and time-series forms' math (taichi_flap/model/kinematic_forms.py)."""
import math

import numpy as np
import pytest

from taichi_flap.model import kinematic_forms as kf


def test_amplitude_phase_and_cos_sin_are_the_same_series():
    rng = np.random.default_rng(3)
    X, delta = rng.uniform(0, 40, 5), rng.uniform(-math.pi, math.pi, 5)
    a, b = kf.amplitude_phase_to_cos_sin(X, delta)
    s = np.linspace(0, 1, 37)
    for k in range(5):  # X cos(2 pi k s + delta) == a cos + b sin, to round-off
        w = 2 * math.pi * (k + 1) * s
        assert np.allclose(X[k] * np.cos(w + delta[k]), a[k] * np.cos(w) + b[k] * np.sin(w), atol=1e-12, rtol=0)
    X2, d2 = kf.cos_sin_to_amplitude_phase(a, b)
    assert np.allclose(X2, X, atol=1e-12) and np.allclose(np.cos(d2 - delta), 1.0, atol=1e-12)


def test_fourier_rates_are_the_exact_derivatives():
    """x' and x'' against central differences of x (step 1e-6 of the period: truncation ~1e-9
    relative for these harmonics, so 1e-6 relative is a safe bound that a wrong factor k fails)."""
    rng = np.random.default_rng(4)
    c = rng.normal(size=(2, 1 + 2 * 4))
    f = np.array([25.0, 33.4])
    t = np.linspace(0, 1 / 25.0, 11)
    h = 1e-6 / 33.4
    x, dx, ddx = kf.fourier_series(c, f, np.broadcast_to(t, (2, t.size)))
    xp, dxp, _ = kf.fourier_series(c, f, np.broadcast_to(t + h, (2, t.size)))
    xm, dxm, _ = kf.fourier_series(c, f, np.broadcast_to(t - h, (2, t.size)))
    scale1, scale2 = np.abs(dx).max(), np.abs(ddx).max()
    assert np.abs((xp - xm) / (2 * h) - dx).max() < 1e-6 * scale1
    assert np.abs((dxp - dxm) / (2 * h) - ddx).max() < 1e-6 * scale2


@pytest.mark.parametrize("m,uniform", [(24, True), (25, True), (17, False), (18, False)])
def test_trigonometric_interpolation_passes_through_every_sample(m, uniform):
    rng = np.random.default_rng(m)
    s = np.arange(m) / m if uniform else np.sort(np.arange(m) / m + rng.uniform(-0.2, 0.2, m) / m)
    y = rng.normal(size=m) * 10
    c = kf.trigonometric_interpolation(s, y)
    assert len(c) == 1 + 2 * (m // 2)
    assert np.abs(kf.evaluate_fourier_phase(c, s) - y).max() < 1e-9 * np.abs(y).max()  # exact up to round-off


def test_trigonometric_interpolation_of_a_band_limited_motion_is_the_motion():
    """Samples of a 3-harmonic series: the interpolant is that series (velocity and acceleration too)."""
    c_true = np.array([5.0, 30.0, -10.0, 4.0, 2.0, -1.0, 0.5])
    s = np.arange(16) / 16
    c = kf.trigonometric_interpolation(s, kf.evaluate_fourier_phase(c_true, s))
    assert np.allclose(c[:7], c_true, atol=1e-12) and np.allclose(c[7:], 0.0, atol=1e-12)


def test_clustered_samples_are_refused():
    s = np.array([0.0, 0.1, 0.1 + 1e-9, 0.5, 0.7])
    with pytest.raises(ValueError, match="unevenly spaced|same time"):
        kf.trigonometric_interpolation(s, np.arange(5.0))


def test_one_cycle_takes_the_cycle_from_the_table():
    t = np.arange(11) * 0.004  # 0 .. 0.04 s, last sample = first: one cycle of 0.04 s
    ang = {a: 10 * np.cos(2 * math.pi * t / 0.04) for a in kf.ANGLES}
    phase, angles, f = kf.one_cycle(t, ang, "s")
    assert f == pytest.approx(25.0) and len(phase) == 10 and len(angles["weaving"]) == 10
    # open table (no repeated end sample), equally spaced: the period is span + one interval
    phase, angles, f = kf.one_cycle(t[:-1], {a: v[:-1] for a, v in ang.items()}, "s")
    assert f == pytest.approx(25.0)
    with pytest.raises(ValueError, match="differs from the first"):
        bad = dict(ang, pitching=ang["pitching"] + np.linspace(0, 1, 11))
        kf.one_cycle(t, bad, "s", frequency_hz=25.0)  # with f given, the last sample ends the cycle
    with pytest.raises(ValueError, match="needs the frequency"):
        kf.one_cycle(t * 25, ang, "cycles")


def test_read_time_series_accepts_the_field_names():
    text = "t_over_T,stroke_deg,deviation_deg,rotation_deg\n0,1,2,3\n0.5,4,5,6\n"
    t, angles, kind = kf.read_time_series(text)
    assert kind == "cycles" and list(angles) == list(kf.ANGLES) and angles["pitching"].tolist() == [3, 6]
    with pytest.raises(ValueError, match="exactly one column of the flapping"):
        kf.read_time_series("t,stroke_deg,rotation_deg\n0,1,2\n")
