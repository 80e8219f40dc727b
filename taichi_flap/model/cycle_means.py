"""Host-side figures that the engine and the reference both compute from their per-step or
cycle-mean arrays, written once: the trapezoidal cycle mean (docs/MODEL.md section 11), the treated
power (negative_power, section 10) and its cycle mean (power_quadrature, section 11) and the
induced power factor k (Eq. M-7, section 6b; the ideal induced power at the flight condition is
taichi_flap.engine.reference_momentum.ideal_induced_power, Glauert's disc, used by both engines). The kernels keep their
own trapezoid (kernels/bemt.py `reduce_cycle`); these are the NumPy versions."""
from __future__ import annotations

import numpy as np


def cycle_mean(x):
    """Cycle mean over the n_t points of axis 1 by the trapezoidal rule (section 11): the first and
    last point (the same phase of the cycle) weigh one half. Row by row, so a row's result does not
    depend on the batch."""
    n = x.shape[1]
    return (np.sum(x, axis=1) - 0.5 * (x[:, 0] + x[:, -1])) / (n - 1)


def treated_power(power, negative_power: str):
    """The power the cycle mean counts, sample by sample (negative_power, section 10): |P| (negative
    work costs as much as positive, as printed) or max(P, 0) (negative work is lost at no cost)."""
    if negative_power == "abs":
        return np.abs(power)
    if negative_power == "positive_part":
        return np.maximum(power, 0.0)
    raise ValueError(f"unknown negative_power {negative_power!r}")


def treated_cycle_mean(power, negative_power: str, power_quadrature: str):
    """Cycle mean over axis 1 of the signed power's treatment, |P| or max(P, 0) by `negative_power`
    (section 10), by `power_quadrature` (section 11): 'trapezoid', the trapezoidal rule on the
    treated samples; 'interpolant', the exact mean of the treated linear interpolant between the
    samples: interval by interval the trapezoid where both ends share a sign, and across a zero
    crossing (a b < 0) the integral of the interpolant's treatment, (a^2 + b^2) / (2 (|a| + |b|))
    for |P| and max(a, b)^2 / (2 (|a| + |b|)) for max(P, 0), per unit interval."""
    power = np.asarray(power, dtype=np.float64)
    treated = treated_power(power, negative_power)
    if power_quadrature == "trapezoid":
        return cycle_mean(treated)
    if power_quadrature != "interpolant":
        raise ValueError(f"unknown power_quadrature {power_quadrature!r}")
    a, b = power[:, :-1], power[:, 1:]
    interval = 0.5 * (treated[:, :-1] + treated[:, 1:])
    crossing = a * b < 0.0
    ends = np.where(crossing, np.abs(a) + np.abs(b), 1.0)
    top = a * a + b * b if negative_power == "abs" else np.maximum(a, b) ** 2
    interval = np.where(crossing, 0.5 * top / ends, interval)
    return np.sum(interval, axis=1) / (power.shape[1] - 1)


def induced_power_factor(power_aero, p_ideal):
    """k = P_aero / P_ideal (Eq. M-7), both in W; NaN where P_ideal is not positive."""
    return np.where(p_ideal > 0.0, power_aero / np.where(p_ideal > 0.0, p_ideal, 1.0), np.nan)
