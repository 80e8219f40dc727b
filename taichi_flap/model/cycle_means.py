"""Host-side figures that the engine and the reference both compute from their per-step or
cycle-mean arrays, written once: the trapezoidal cycle mean (docs/MODEL.md section 11) and the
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


def induced_power_factor(power_aero, p_ideal):
    """k = P_aero / P_ideal (Eq. M-7), both in W; NaN where P_ideal is not positive."""
    return np.where(p_ideal > 0.0, power_aero / np.where(p_ideal > 0.0, p_ideal, 1.0), np.nan)
