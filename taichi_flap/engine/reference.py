"""Plain NumPy reference implementation of the flapping-wing blade-element-momentum model.

This module is the independent reference for the Taichi engine: it implements the contract of
``docs/MODEL.md`` (thesis Faisal 2016, Chapter 3, sections 3.1-3.2) directly and readably, with
vectorised NumPy arrays shaped (P, T, S) = (parameter sets, time steps, span elements). It is the
small-grid check of the kernels and the baseline of the benchmarks, so it favours clarity over
speed and recomputes the wing geometry itself (it does not call the geometry functions of
``taichi_flap.model``; only constants and the input dataclasses are taken from there).

Equation numbers in the comments (``Eq. 3-xx``) are those of the thesis; section numbers (``§n``)
are those of ``docs/MODEL.md``.

An insect has one wing pair or two in tandem (dragonfly, §12, thesis 3.2.2): every pair is
evaluated by :func:`evaluate_pair` with its own geometry and time grid; the hindwing sees the
forewing's axial induction through its normal velocity (Eq. 3-44), and the pairs' forces and
treated powers are added (Eqs. 3-48, 3-49).

Entry point: :func:`evaluate`. One pair runs through the stages that mirror the kernel's:

1. :func:`kinematics`           angles, rates, span-vector derivatives (Eqs. 3-4..3-11)
2. :func:`flow_state`           element velocities before induction (Eq. 3-12)
3. :func:`induction`            the fixed-point induction solve, :func:`solve_induction` (3.2.3), or
   :func:`momentum_induction`   the annulus momentum balance of §6b (``induced_flow: momentum``)
4. :func:`element_loads`        w (Eq. 3-29 or Eq. M-6), alpha and the loads per unit span (Eqs. 3-13..3-18, 3-22)
5. :func:`span_sums_and_power`  span sums, moments, L/W, T/W and power (Eqs. 3-20..3-24)
6. :func:`reduce_cycle`         the cycle means (:func:`cycle_mean`, §11)

Kinematic parameters are read by the symbols and indices of ``taichi_flap.model.parameters``; a pair
whose kinematics are a Fourier series (``parameters.PairLayout``, form ``fourier`` or
``time_series``) has its angles and their exact rates from :func:`kinematic_forms.fourier_series`.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from . import reference_momentum as momentum
from ..model.insect import (SECTION_LIFT_SLOPE, GRAVITY, WINGS_PER_PAIR, FlightCondition, Insect,
    ModelOptions, Resolution, Wing, mass_per_span)
from ..model.cycle_means import cycle_mean, induced_power_factor, treated_cycle_mean
from ..model.options import (DEGENERATE_EPSILON, DICKINSON_1999_DRAG, DICKINSON_1999_LIFT,
    ROBOFLY_DEINDUCED_DRAG, ROBOFLY_DEINDUCED_LIFT, ROBOFLY_DEINDUCED_SMOOTHING_SQ, SINUSOIDAL_DRAG, SINUSOIDAL_LIFT, history_element)
from ..model.kinematic_forms import fourier_series
from ..model.parameters import (FORM_FOURIER, I_FREQUENCY, I_STROKE_PLANE, PARAMETERS, PARAMETERS_14,
    SERIES_SYMBOLS, PairLayout)
from ..model.options import ROTATION_EDGE_BAND

__all__ = ["evaluate", "evaluate_pair", "wing_geometry", "parameter_columns", "kinematics", "flow_state",
           "blade_flow", "force_coefficients", "solve_induction", "induction", "momentum_induction", "aero_forces",
           "element_loads", "span_sums_and_power", "cycle_mean", "reduce_cycle", "aerodynamic_work_rate",
           "flight_direction", "flight_path", "PairKinematics", "FlowState", "MomentumFlow", "ElementLoads", "PairSums"]

N_WING = WINGS_PER_PAIR

# Eq. 3-2 / Table 3-2 (hawk moth real wing), transcribed from the thesis table independently of
# model.py. Coefficients a..e in ascending powers of r_hat.
_HM_UPPER = (0.0558, 0.4099, 0.4396, -0.6422, 0.0000)  # 0.01 <= r_hat <= 1.00
_HM_LOWER_1 = (-0.2001, -1.9499, 7.5672, -14.2696, 15.2123)  # r_hat < 0.37
_HM_LOWER_2 = (-0.6591, 3.4988, -10.5598, 9.8870, 0.0000)  # 0.37 <= r_hat < 0.61
_HM_LOWER_3 = (-0.7647, 3.1200, -5.2961, 3.2217, 0.0000)  # r_hat >= 0.61
_QUADRATURE_POINTS = 100_000  # §2: midpoint rule for the numerical area

OUTPUT_KEYS = (
    "lift_to_weight",
    "thrust_to_weight",
    "power_aero_per_kg",
    "power_inertial_per_kg",
    "power_total_per_kg",
    "power_total_zero_storage_per_kg",
    "power_total_perfect_storage_per_kg",
    "mean_lift_coefficient",
    "mean_drag_coefficient",
    "induction_mean_iterations",
    "induction_max_iterations",
    "induction_not_converged_fraction",
    "induction_limited_fraction",
    "induction_degenerate_fraction",
    "ideal_induced_power_per_kg",  # Eq. M-7 (§6b), every induced_flow
    "induced_power_factor",  # k = P_aero / P_ideal (NaN where the thrust along t̂ is not positive)
)
HISTORY_KEYS = (
    "time",
    "lift_to_weight_t",
    "thrust_to_weight_t",
    "power_aero_t",
    "power_inertial_t",
    "alpha_75",
    "w_rel_75",
    "axial_induction_75",
    "tangential_induction_75",
    "tip_path",
)
# Tandem wings (§12): per-pair cycle means, shape (P, n_pairs), also for one pair (n_pairs = 1).
PAIR_OUTPUT_KEYS = (
    "lift_to_weight_by_pair",
    "thrust_to_weight_by_pair",
    "power_aero_per_kg_by_pair",
    "power_inertial_per_kg_by_pair",
    "induced_velocity_by_pair",  # §6b: disc-area-weighted mean v_k, m/s (0 unless induced_flow: momentum)
    "disc_area_m2_by_pair",  # §6b, Eq. M-1
)
# Per-pair histories, shape (P, n_t, n_pairs) ("tip_path_by_pair": (P, n_t, n_pairs, 3)).
PAIR_HISTORY_KEYS = (
    "alpha_75_by_pair",
    "w_rel_75_by_pair",
    "axial_induction_75_by_pair",
    "tangential_induction_75_by_pair",
    "tip_path_by_pair",
    "power_aero_t_by_pair",
    "power_inertial_t_by_pair",
    "lift_to_weight_t_by_pair",
)


# ----------------------------------------------------------------------------------------------
# Wing geometry (§2, thesis 3.1.1)


def _quartic(coeffs, x):
    """a + b x + c x^2 + d x^3 + e x^4 (Eq. 3-2)."""
    a, b, c, d, e = coeffs
    return a + b * x + c * x**2 + d * x**3 + e * x**4


def _hawkmoth_chord_hat(r_hat):
    """Normalised chord of the hawk-moth wing: upper minus lower edge, >= 0 (Eq. 3-2, Table 3-2)."""
    r_hat = np.asarray(r_hat, dtype=float)
    lower = np.where(
        r_hat < 0.37,
        _quartic(_HM_LOWER_1, r_hat),
        np.where(r_hat < 0.61, _quartic(_HM_LOWER_2, r_hat), _quartic(_HM_LOWER_3, r_hat)),
    )
    return np.maximum(_quartic(_HM_UPPER, r_hat) - lower, 0.0)


# Eq. 3-3 / Table 3-3 (dragonfly real wings): (upper, lower) coefficients a..f, ascending powers.
_DF_EDGES = {
    "dragonfly_forewing_real": ((0.0154, 0.4146, -0.4984, -2.6774, 6.7850, -4.0250),
                                (-0.0273, -1.0711, 3.1849, -5.5107, 5.2309, -1.8304)),
    "dragonfly_hindwing_real": ((0.0321, -0.0206, 0.9173, -4.0000, 6.8385, -3.7509),
                                (-0.0144, -2.6763, 7.6848, -8.9040, 4.5981, -0.7086)),
}


def _quintic(coeffs, x):
    """a + b x + c x^2 + d x^3 + e x^4 + f x^5 (Eq. 3-3)."""
    return sum(c * x**i for i, c in enumerate(coeffs))


def _chord_hat(wing: Wing, r_hat):
    """ĉ(r̂) of the real wing or of the user's table (piecewise linear, constant beyond the ends)."""
    if wing.shape == "hawkmoth_real":
        return _hawkmoth_chord_hat(r_hat)
    if wing.shape in _DF_EDGES:  # Eq. 3-3: upper minus lower edge, >= 0
        upper, lower = _DF_EDGES[wing.shape]
        r_hat = np.asarray(r_hat, dtype=float)
        return np.maximum(_quintic(upper, r_hat) - _quintic(lower, r_hat), 0.0)
    if wing.shape == "table":
        return np.interp(
            r_hat,
            np.asarray(wing.chord_table_span, dtype=float),
            np.asarray(wing.chord_table_chord, dtype=float),
        )
    raise ValueError(f"unknown wing shape {wing.shape!r}")


def _chord(wing: Wing, r, chord_hat_integral):
    """Local chord c(r) in m (Eq. 3-1 or Eq. 3-2 with the scaling of §2)."""
    R = wing.span
    if wing.shape == "tear_drop":
        return 4.0 * wing.mean_chord / math.pi * np.sqrt(1.0 - (r / R) ** 2)  # Eq. 3-1
    c = _chord_hat(wing, r / R) * R  # Eq. 3-2: ĉ read as chord / R
    if wing.real_wing_scaling == "mean_chord":
        s_raw = R**2 * chord_hat_integral
        c = c * (wing.mean_chord * R / s_raw)  # keep the measured c̄ (§2)
    elif wing.real_wing_scaling != "span":
        raise ValueError(f"unknown real_wing_scaling {wing.real_wing_scaling!r}")
    return c


def wing_geometry(wing: Wing, n_span: int) -> dict:
    """Span stations and every geometric constant the model needs (§2).

    Returns r (m, midpoints), dr, r_hat, c (chord at r), S (area of one wing), AR, C_t,
    m_prime (wing mass per unit span at r, kg/m) and r2 (radius of gyration, m).
    """
    R = wing.span
    if wing.shape not in ("tear_drop", "hawkmoth_real", "table", *_DF_EDGES):
        raise ValueError(f"unknown wing shape {wing.shape!r}")
    x = (np.arange(_QUADRATURE_POINTS) + 0.5) / _QUADRATURE_POINTS  # midpoints on [0, 1]
    if wing.shape == "tear_drop":
        chord_hat_integral = None
        S = wing.mean_chord * R  # tear-drop area is c̄R exactly (§2)
    else:
        chord_hat_integral = float(np.mean(_chord_hat(wing, x)))  # ∫₀¹ ĉ dr̂, midpoint rule
        if wing.real_wing_scaling == "mean_chord":
            S = wing.mean_chord * R
        else:
            S = R**2 * chord_hat_integral
    AR = R**2 / S  # aspect ratio of one wing
    if wing.translational_coefficient is not None:
        C_t = float(wing.translational_coefficient)
    else:
        C_t = math.pi * AR / (2.0 * (1.0 + math.sqrt((math.pi * AR / (2.0 * math.pi)) ** 2 + 1.0)))  # Eq. 3-19

    dr = R / n_span
    r = (np.arange(n_span) + 0.5) * dr  # element midpoints
    c = _chord(wing, r, chord_hat_integral)
    m_prime = mass_per_span(wing, c, dr)  # Eq. 3-15 mass per unit span, normalised so Σm'dr = m_wing (§2)

    # radius of gyration r2 = sqrt(∫c r² dr / S), integral by the same midpoint rule as the area
    rq = x * R
    r2 = math.sqrt(float(np.sum(_chord(wing, rq, chord_hat_integral) * rq**2)) * (R / _QUADRATURE_POINTS) / S)
    return dict(r=r, dr=dr, r_hat=r / R, c=c, S=S, AR=AR, C_t=C_t, m_prime=m_prime, r2=r2)


# ----------------------------------------------------------------------------------------------
# Rotation matrices (§4, thesis 3.1.3), batched: angle arrays of any shape -> (..., 3, 3)


def _rot_beta(b):
    c, s = np.cos(b), np.sin(b)
    o, z = np.ones_like(b), np.zeros_like(b)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, s], -1), np.stack([z, -s, c], -1)], -2)


def _rot_theta(t):
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([np.stack([c, z, -s], -1), np.stack([z, o, z], -1), np.stack([s, z, c], -1)], -2)


def _rot_phi(p):
    c, s = np.cos(p), np.sin(p)
    o, z = np.ones_like(p), np.zeros_like(p)
    return np.stack([np.stack([c, s, z], -1), np.stack([-s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _rot_eta(e):
    c, s = np.cos(e), np.sin(e)
    o, z = np.ones_like(e), np.zeros_like(e)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _stroke_to_wing(phi, theta, frame_order):
    """T: stroke-plane -> wing frame (§4, NOTES 2)."""
    if frame_order == "eq_3_21":
        return _rot_theta(-theta) @ _rot_phi(phi)  # span vector = arms of Eq. 3-21
    if frame_order == "printed":
        return _rot_phi(phi) @ _rot_theta(theta)  # V_φ = R_φ R_θ R_β V_e as printed (3.2.1)
    raise ValueError(f"unknown frame_order {frame_order!r}")


def _matvec(M, v):
    return np.einsum("...ij,...j->...i", M, v)


# ----------------------------------------------------------------------------------------------
# Kinematics (§3, thesis 3.1.2) and their time derivatives (§5)


def _angles(p, t, pitch_sign):
    """φ, θ, η at times t (Eqs. 3-4, 3-5, 3-6; NOTES 1). p: thesis symbol -> (P, 1) column."""
    omega_0 = 2.0 * math.pi * p["f"]
    phi = p["phi_m"] / np.arcsin(p["K"]) * np.arcsin(p["K"] * np.sin(omega_0 * t + p["Phi_phi"])) + p["phi_0"]  # Eq. 3-4
    theta = p["theta_m"] * np.cos(p["N"] * omega_0 * t + p["Phi_theta"]) + p["theta_0"]  # Eq. 3-5 (theta; body printed under Eq. 3-6, NOTES 1)
    eta = (
        p["eta_m"] / np.tanh(p["C_eta"]) * np.tanh(p["C_eta"] * np.sin(omega_0 * t + pitch_sign * p["Phi_eta"]))
        + p["eta_0"]
    )  # Eq. 3-6 (eta; body printed under Eq. 3-5, NOTES 1), pitch phase sign s_η (§3)
    return phi, theta, eta


def _angle_rates_analytic(p, t, pitch_sign):
    """Exact first and second derivatives of φ, θ, η (§5, `analytic`)."""
    omega_0 = 2.0 * math.pi * p["f"]
    # weaving, Eq. 3-4
    A = p["phi_m"] / np.arcsin(p["K"])
    K = p["K"]
    chi = omega_0 * t + p["Phi_phi"]
    q = 1.0 - K**2 * np.sin(chi) ** 2
    dphi = A * K * omega_0 * np.cos(chi) / np.sqrt(q)
    ddphi = A * K * omega_0**2 * (K**2 - 1.0) * np.sin(chi) / q**1.5
    # flapping, Eq. 3-5 (theta; body printed under Eq. 3-6, NOTES 1)
    arg = p["N"] * omega_0 * t + p["Phi_theta"]
    dtheta = -p["theta_m"] * p["N"] * omega_0 * np.sin(arg)
    ddtheta = -p["theta_m"] * p["N"] ** 2 * omega_0**2 * np.cos(arg)
    # pitching, Eq. 3-6 (eta; body printed under Eq. 3-5, NOTES 1)
    B = p["eta_m"] / np.tanh(p["C_eta"])
    chi_eta = omega_0 * t + pitch_sign * p["Phi_eta"]
    g = p["C_eta"] * np.sin(chi_eta)
    dg = p["C_eta"] * omega_0 * np.cos(chi_eta)
    ddg = -p["C_eta"] * omega_0**2 * np.sin(chi_eta)
    tanh_g = np.tanh(g)
    sech2 = 1.0 - tanh_g**2
    deta = B * sech2 * dg
    ddeta = B * (sech2 * ddg - 2.0 * sech2 * tanh_g * dg**2)
    return dphi, ddphi, dtheta, ddtheta, deta, ddeta


def _wing_angular_velocity(phi, theta, dphi, dtheta, frame_order):
    """ω: angular velocity of the wing frame (without pitch) in the stroke-plane frame, skew(ω) = Ṫᵀ T (§4)."""
    if frame_order == "eq_3_21":
        return np.stack([dtheta * np.sin(phi), -dtheta * np.cos(phi), dphi], -1)
    return np.stack([dphi * np.sin(theta), dtheta, dphi * np.cos(theta)], -1)


def _wing_angular_acceleration(phi, theta, dphi, dtheta, ddphi, ddtheta, frame_order):
    """ω̇, the time derivative of _wing_angular_velocity (analytic mode only)."""
    if frame_order == "eq_3_21":
        return np.stack(
            [
                ddtheta * np.sin(phi) + dtheta * dphi * np.cos(phi),
                -ddtheta * np.cos(phi) + dtheta * dphi * np.sin(phi),
                ddphi,
            ],
            -1,
        )
    return np.stack(
        [
            ddphi * np.sin(theta) + dphi * dtheta * np.cos(theta),
            ddtheta,
            ddphi * np.cos(theta) - dphi * dtheta * np.sin(theta),
        ],
        -1,
    )


def _fd_first(x, dt):
    """First derivative along axis 1: forward at i=0 (Eq. 3-9), central inside (Eq. 3-10), backward at the end (Eq. 3-11)."""
    d = np.empty_like(x)
    d[:, 1:-1] = (x[:, 2:] - x[:, :-2]) / (2.0 * dt)  # Eq. 3-10
    d[:, :1] = (x[:, 1:2] - x[:, 0:1]) / dt  # Eq. 3-9
    d[:, -1:] = (x[:, -1:] - x[:, -2:-1]) / dt  # Eq. 3-11
    return d


def _fd_second(x, dt):
    """Second derivative along axis 1: three-point formula, on points (0,1,2) and (n-3,n-2,n-1) at the ends (§5)."""
    d = np.empty_like(x)
    dt2 = dt * dt
    d[:, 1:-1] = (x[:, 2:] - 2.0 * x[:, 1:-1] + x[:, :-2]) / dt2
    d[:, :1] = (x[:, 2:3] - 2.0 * x[:, 1:2] + x[:, 0:1]) / dt2
    d[:, -1:] = (x[:, -1:] - 2.0 * x[:, -2:-1] + x[:, -3:-2]) / dt2
    return d


def parameter_columns(params14) -> dict:
    """One pair's (P, 14) parameter array (SI) -> {thesis symbol: (P, 1) column} (parameters.PARAMETERS)."""
    return {prm.symbol: params14[:, prm.index:prm.index + 1] for prm in PARAMETERS}


@dataclass
class PairKinematics:
    """One wing pair's motion on its own time grid, arrays (P, T) unless noted (§3-§5)."""

    parameters: dict  # thesis symbol -> (P, 1) column of the parameter vector (SI)
    dt: np.ndarray  # (P, 1) time step, s
    t: np.ndarray  # (P, T) time, s
    phi: np.ndarray  # weaving angle φ, rad (Eq. 3-4)
    theta: np.ndarray  # flapping angle θ, rad (Eq. 3-5)
    eta: np.ndarray  # pitching angle η, rad (Eq. 3-6)
    dphi: np.ndarray  # rates, rad/s (Eqs. 3-9..3-11 or exact)
    dtheta: np.ndarray
    deta: np.ndarray
    ddeta: np.ndarray  # rad/s²
    R_beta: np.ndarray  # (P, 1, 3, 3) earth -> stroke plane
    T: np.ndarray  # (P, T, 3, 3) stroke plane -> wing (frame_order)
    Q: np.ndarray  # (P, T, 3, 3) earth -> wing, T R_β
    R_eta: np.ndarray  # (P, T, 3, 3) wing -> blade
    span_stroke: np.ndarray  # (P, T, 3) span unit vector in the stroke-plane frame (first row of T)
    span_earth: np.ndarray  # (P, T, 3) span unit vector in the earth frame, ê = Qᵀ x̂ (tip path / R)
    span_earth_rate: np.ndarray  # (P, T, 3) ė, 1/s
    span_earth_acceleration: np.ndarray  # (P, T, 3) ë, 1/s²
    omega: np.ndarray  # (P, T, 3) angular velocity of the wing frame without pitch, stroke-plane frame, rad/s


def series_columns(params, layout: PairLayout) -> dict:
    """One pair's (P, width) Fourier-form vector (SI) -> {"f", "beta": (P, 1), "phi", "theta", "eta":
    (P, 1 + 2n) coefficients [x0, a1, b1, ...] in rad} (parameters.PairLayout)."""
    out = {"f": params[:, I_FREQUENCY:I_FREQUENCY + 1], "beta": params[:, I_STROKE_PLANE:I_STROKE_PLANE + 1]}
    for symbol, offset, n in zip(SERIES_SYMBOLS, layout.series_offsets(), layout.harmonics):
        out[symbol] = params[:, offset:offset + 1 + 2 * int(n)]
    return out


def _series_angles(p, t):
    """φ, θ, η and their first and second time derivatives from the Fourier series (§3, Fourier form)."""
    return tuple(fourier_series(p[symbol], p["f"], t) for symbol in SERIES_SYMBOLS)


def kinematics(params14, n_t: int, options: ModelOptions, layout: PairLayout = PARAMETERS_14) -> PairKinematics:
    """Stage 1 (§3-§5, thesis 3.1.2-3.1.4): angles (Eqs. 3-4..3-6, or a Fourier series per angle),
    frames, angular rates and span-vector derivatives (finite differences of Eqs. 3-9..3-11, or
    exact) on n_t points over one cycle of this pair, both ends included."""
    series = layout.code == FORM_FOURIER
    p = series_columns(params14, layout) if series else parameter_columns(params14)
    pitch_sign = float(options.pitch_phase_sign)
    f = p["f"]
    dt = 1.0 / (f * (n_t - 1))  # (P, 1)
    t = np.arange(n_t)[None, :] * dt  # (P, T)
    if series:
        (phi, dphi_s, ddphi_s), (theta, dtheta_s, ddtheta_s), (eta, deta_s, ddeta_s) = _series_angles(p, t)
    else:
        phi, theta, eta = _angles(p, t, pitch_sign)

    # frames (§4): earth -> stroke plane (R_β) -> wing (T) -> blade (R_η)
    R_beta = _rot_beta(p["beta"][:, 0])[:, None, :, :]
    T = _stroke_to_wing(phi, theta, options.frame_order)
    Q = T @ R_beta
    R_eta = _rot_eta(eta)
    span_stroke = T[..., 0, :]
    span_earth = Q[..., 0, :]

    if options.derivatives == "finite_difference":
        dt3 = dt[:, :, None]
        dphi, dtheta, deta = _fd_first(phi, dt), _fd_first(theta, dt), _fd_first(eta, dt)  # Eqs. 3-9..3-11
        ddeta = _fd_second(eta, dt)
        span_earth_rate = _fd_first(span_earth, dt3)  # ė, Eqs. 3-9..3-11
        span_earth_acceleration = _fd_second(span_earth, dt3)  # ë
        omega = _wing_angular_velocity(phi, theta, dphi, dtheta, options.frame_order)
    elif options.derivatives == "analytic":
        if series:
            dphi, ddphi, dtheta, ddtheta, deta, ddeta = dphi_s, ddphi_s, dtheta_s, ddtheta_s, deta_s, ddeta_s
        else:
            dphi, ddphi, dtheta, ddtheta, deta, ddeta = _angle_rates_analytic(p, t, pitch_sign)
        omega = _wing_angular_velocity(phi, theta, dphi, dtheta, options.frame_order)
        omega_dot = _wing_angular_acceleration(phi, theta, dphi, dtheta, ddphi, ddtheta, options.frame_order)
        stroke_to_earth = np.swapaxes(R_beta, -1, -2)
        rate_stroke = _cross(omega, span_stroke)  # ė = ω × ê
        acceleration_stroke = _cross(omega_dot, span_stroke) + _cross(omega, _cross(omega, span_stroke))  # ë = ω̇×ê + ω×(ω×ê)
        span_earth_rate = _matvec(stroke_to_earth, rate_stroke)
        span_earth_acceleration = _matvec(stroke_to_earth, acceleration_stroke)
    else:
        raise ValueError(f"unknown derivatives {options.derivatives!r}")
    return PairKinematics(parameters=p, dt=dt, t=t, phi=phi, theta=theta, eta=eta, dphi=dphi, dtheta=dtheta, deta=deta,
                          ddeta=ddeta, R_beta=R_beta, T=T, Q=Q, R_eta=R_eta, span_stroke=span_stroke,
                          span_earth=span_earth, span_earth_rate=span_earth_rate,
                          span_earth_acceleration=span_earth_acceleration, omega=omega)


# ----------------------------------------------------------------------------------------------
# Flow state per element (§5, Eq. 3-12), angle of attack (§7) and the induced flow (§6, thesis 3.2.1, 3.2.3)


@dataclass
class FlowState:
    """Velocities of the elements before induction, arrays (P, T, S) unless noted (§5, Eq. 3-12)."""

    r: np.ndarray  # (1, 1, S) element radius, m
    v_y: np.ndarray  # wing-frame in-plane and normal velocity, m/s (Eq. 3-12; v_z × (1 + a_f) for a hindwing, Eq. 3-44)
    v_z: np.ndarray
    u_flap: np.ndarray  # flapping-only blade-frame velocity, m/s (Eq. 3-15)
    v_flap: np.ndarray
    a_u: np.ndarray  # blade-frame acceleration a_η = R_η a_φ, m/s² (NOTES 7)
    a_v: np.ndarray
    blade_acceleration_per_radius: np.ndarray  # (P, T, 3) R_η Q ë, 1/s² (element k: r_k times this)
    cos_eta: np.ndarray  # cos η, sin η, η broadcast to (P, T, S)
    sin_eta: np.ndarray
    eta: np.ndarray
    r_hat: np.ndarray  # (P, T, S) r / R


def flow_state(kin: PairKinematics, geometry: dict, speed: float, path, vz_factor=None) -> FlowState:
    """Stage 2 (§5, Eq. 3-12): V_w = Q (r ė + V d̂_p) per element and step, the blade-frame flapping
    velocity and acceleration. vz_factor: None or (P, T, S) multiplying v_z (hindwing in the
    forewing's slipstream, Eq. 3-44, §12); Eq. 3-29 applies the induction in `element_loads`."""
    Q, R_eta = kin.Q, kin.R_eta
    wing_rate = _matvec(Q, kin.span_earth_rate)  # wing-frame flapping velocity per unit radius (P, T, 3)
    wing_direction = _matvec(Q, np.broadcast_to(path, wing_rate.shape))  # wing-frame flight direction
    blade_rate = _matvec(R_eta, wing_rate)  # blade-frame flapping velocity per unit radius
    blade_acceleration = _matvec(R_eta @ Q, kin.span_earth_acceleration)  # blade-frame acceleration per unit radius
    r = geometry["r"][None, None, :]  # (1, 1, S)
    v_y = r * wing_rate[..., 1:2] + speed * wing_direction[..., 1:2]  # V_w = Q (v_flap,e + V d̂_p), Eq. 3-12
    v_z = r * wing_rate[..., 2:3] + speed * wing_direction[..., 2:3]
    if vz_factor is not None:
        v_z = v_z * vz_factor  # hindwing: v_z (1 + a_f) of the forewing, Eq. 3-44 (§12)
    shape = v_y.shape
    return FlowState(
        r=r, v_y=v_y, v_z=v_z,
        u_flap=r * blade_rate[..., 1:2],  # Eq. 3-15
        v_flap=r * blade_rate[..., 2:3],
        a_u=r * blade_acceleration[..., 1:2],  # a_η = R_η a_φ (NOTES 7)
        a_v=r * blade_acceleration[..., 2:3],
        blade_acceleration_per_radius=blade_acceleration,
        cos_eta=np.broadcast_to(np.cos(kin.eta)[:, :, None], shape),
        sin_eta=np.broadcast_to(np.sin(kin.eta)[:, :, None], shape),
        eta=np.broadcast_to(kin.eta[:, :, None], shape),
        r_hat=np.broadcast_to(geometry["r_hat"][None, None, :], shape),
    )


def _wrap_half_pi(x):
    """Wrap into [−π/2, π/2)."""
    return x - math.pi * np.floor(x / math.pi + 0.5)


def blade_flow(w_y, w_z, cos_eta, sin_eta, eta, angle_of_attack):
    """Blade-frame velocity (u, v) = rows 2, 3 of R_η (v_x, w_y, w_z) and α (Eq. 3-28, §7, NOTES 3)."""
    u = cos_eta * w_y - sin_eta * w_z
    v = sin_eta * w_y + cos_eta * w_z
    if angle_of_attack == "velocity":
        alpha = _wrap_half_pi(np.arctan2(v, u))  # α = atan(v/u) from the blade-frame velocity
    elif angle_of_attack == "printed":
        alpha = _wrap_half_pi(eta - np.arctan2(w_z, w_y))  # Eq. 3-28 literally: α = η − ψ
    else:
        raise ValueError(f"unknown angle_of_attack {angle_of_attack!r}")
    return u, v, alpha


def force_coefficients(alpha, C_t, wing: Wing, options: ModelOptions):
    """Steady C_L(α), C_D(α) of the `coefficients` model (§8), α in [−π/2, π/2) (§7). C_L is odd in
    α and C_D even: the fits, defined for 0 ≤ α ≤ 90°, are applied to |α| and C_L takes the sign of α."""
    model = options.coefficients
    if model == "thesis":
        return C_t * np.sin(2.0 * alpha), wing.drag_coefficient_0 * np.cos(alpha) ** 2 + \
            wing.drag_coefficient_90 * np.sin(alpha) ** 2  # Eqs. 3-33, 3-34
    if model == "sinusoidal":  # the peer's forms
        return SINUSOIDAL_LIFT * np.sin(2.0 * alpha), SINUSOIDAL_DRAG[0] + SINUSOIDAL_DRAG[1] * np.sin(alpha) ** 2
    sign = np.sign(alpha)
    alpha_deg = np.degrees(np.abs(alpha))
    if model == "dickinson_1999":
        l0, l1, l2, l3 = DICKINSON_1999_LIFT
        d0, d1, d2, d3 = DICKINSON_1999_DRAG
        lift = l0 + l1 * np.sin(np.radians(l2 * alpha_deg + l3))
        drag = d0 + d1 * np.cos(np.radians(d2 * alpha_deg + d3))
    elif model == "robofly_deinduced":  # Eq. M-9 (section 8b)
        d0, d1, d3 = ROBOFLY_DEINDUCED_DRAG
        sin_a = np.abs(np.sin(alpha))  # |C_L| = A |sin a| |cos a| (sin^2 a + sin^2 s)^(-1/4)
        lift = ROBOFLY_DEINDUCED_LIFT * sin_a * np.abs(np.cos(alpha)) / (sin_a ** 2 + ROBOFLY_DEINDUCED_SMOOTHING_SQ) ** 0.25
        drag = d0 + d1 * np.cos(2.0 * np.abs(alpha) + np.radians(d3))
    elif model == "table":
        table = options.coefficient_table
        lift = np.interp(alpha_deg, table.alpha_deg, table.lift)
        drag = np.interp(alpha_deg, table.alpha_deg, table.drag)
    else:
        raise ValueError(f"unknown coefficients {model!r}")
    return sign * lift, drag


def solve_induction(v_y, v_z, cos_eta, sin_eta, eta, r_hat, sigma, C_t, wing: Wing, options: ModelOptions,
                    early_exit=True):
    """Fixed-point solve for a, a' per element-step (§6, thesis 3.2.3, Eqs. 3-29..3-42).

    All inputs are flat arrays of the same length (one entry per element-step). Every element-step
    iterates until its own stopping test passes (a mask freezes the converged ones, which is the
    same as a per-element early exit). Returns a, a', iterations, not_converged, limited, degenerate.

    early_exit=True computes each sweep on the still-active element-steps only (compacted);
    early_exit=False is the plain vectorised form: every sweep is computed on all element-steps and
    the stopped ones are kept by a mask, until none is active. Both give the same numbers; only the
    work differs (the bench reports both as baselines).
    """
    settings = options.induction
    n = v_y.size
    a = np.full(n, float(settings.initial))
    ap = np.full(n, float(settings.initial))
    iterations = np.zeros(n, dtype=np.int64)
    limited = np.zeros(n, dtype=bool)
    degenerate = np.zeros(n, dtype=bool)
    active = np.ones(n, dtype=bool)
    half_stroke_sign = np.where(v_y >= 0.0, 1.0, -1.0)  # s = +1 when v_y >= 0
    a_max = float(settings.limit)

    everything = slice(None)
    for j in range(1, int(settings.max_iterations) + 1):
        if not active.any():
            break
        idx = np.flatnonzero(active) if early_exit else everything
        a_old, ap_old = a[idx], ap[idx]
        v_y_i, v_z_i = v_y[idx], v_z[idx]
        w_y = v_y_i * (1.0 - ap_old)  # Eq. 3-29
        w_z = v_z_i * (1.0 + a_old)  # Eq. 3-29
        psi = np.arctan2(w_z, np.abs(w_y))  # Eq. 3-29, in-plane speed taken positive
        _, _, alpha = blade_flow(w_y, w_z, cos_eta[idx], sin_eta[idx], eta[idx], options.angle_of_attack)
        CL, CD = force_coefficients(alpha, C_t, wing, options)  # Eqs. 3-33, 3-34 or the `coefficients` model
        CL = -half_stroke_sign[idx] * CL  # sign −s (§6 step 4)
        sin_psi, cos_psi = np.sin(psi), np.cos(psi)
        Cy = CL * sin_psi + CD * cos_psi  # Eq. 3-32
        Cz = CL * cos_psi - CD * sin_psi  # Eq. 3-32
        degenerate_now = (np.abs(sin_psi) < DEGENERATE_EPSILON) | (np.abs(cos_psi) < DEGENERATE_EPSILON)  # 0/0 momentum relations (§6 step 6)

        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            r_hat_i = r_hat[idx]
            if options.tip_loss:
                psi_t = np.arctan(r_hat_i * np.tan(psi))  # Eq. 3-38
                F_m = 2.0 / math.pi * np.arccos(np.exp(-(N_WING / 2.0) * (1.0 - r_hat_i) / np.abs(np.sin(psi_t))))  # Eq. 3-37 with |sin ψ_t|
            else:
                F_m = np.ones_like(r_hat_i)
            sigma_i = sigma[idx]  # Eq. 3-42
            K_a = Cz / (4.0 * sin_psi**2)  # Eq. 3-41
            K_ap = Cy / (4.0 * cos_psi * sin_psi)  # Eq. 3-41
            den_a = F_m - sigma_i * K_a
            den_ap = F_m + sigma_i * K_ap
            a_raw = np.where(den_a > 0.0, sigma_i * K_a / den_a, np.inf)  # Eq. 3-39; no finite solution -> +inf
            ap_raw = np.where(den_ap > 0.0, sigma_i * K_ap / den_ap, np.inf)  # Eq. 3-40
        a_new = np.clip(a_raw, 0.0, a_max)  # limiter, step 7 of 3.2.3
        ap_new = np.clip(ap_raw, 0.0, a_max)
        limited_now = (a_raw < 0.0) | (a_raw > a_max) | (ap_raw < 0.0) | (ap_raw > a_max)
        a_new = np.where(degenerate_now, 0.0, a_new)
        ap_new = np.where(degenerate_now, 0.0, ap_new)
        limited_now = limited_now & ~degenerate_now

        floor, tol = float(settings.tolerance_floor), float(settings.tolerance)
        converged = (np.abs(a_new - a_old) <= tol * np.maximum(np.abs(a_old), floor)) & (
            np.abs(ap_new - ap_old) <= tol * np.maximum(np.abs(ap_old), floor)
        )  # stopping test relative to the old value with a floor (§6 step 9)
        converged = converged | degenerate_now

        if early_exit:
            a[idx], ap[idx] = a_new, ap_new
            iterations[idx] = j
            limited[idx] = limited_now
            degenerate[idx] = degenerate_now
            active[idx[converged]] = False
        else:  # plain: keep the stopped element-steps as they were
            keep = ~active
            a[:] = np.where(keep, a, a_new)
            ap[:] = np.where(keep, ap, ap_new)
            iterations[:] = np.where(keep, iterations, j)
            limited[:] = np.where(keep, limited, limited_now)
            degenerate[:] = np.where(keep, degenerate, degenerate_now)
            active &= ~converged

    return a, ap, iterations, active, limited, degenerate


def induction(flow: FlowState, geometry: dict, wing: Wing, options: ModelOptions, early_exit=True):
    """Stage 3 (§6, thesis 3.2.3): axial and tangential induction a, a' (a' acts on v_y, in the stroke plane; the thesis calls it radial) (P, T, S) of every element-step
    by `solve_induction`, and its counters {iterations, not_converged, limited, degenerate}, each
    (P, T·S). With induced_flow off or momentum: a = a' = 0 and no counters. For a hindwing flow.v_z already
    carries (1 + a_f), so ψ is that of Eq. 3-44."""
    shape = flow.v_y.shape
    if options.induced_flow != "thesis":
        return np.zeros(shape), np.zeros(shape), {}
    P, n_t, n_s = shape
    r, c = geometry["r"], geometry["c"]
    sigma = N_WING * c / (2.0 * math.pi * r)  # Eq. 3-42
    sigma3 = np.broadcast_to(sigma[None, None, :], shape)
    a, ap, iterations, not_converged, limited, degenerate = solve_induction(
        flow.v_y.ravel(), flow.v_z.ravel(), flow.cos_eta.ravel(), flow.sin_eta.ravel(), flow.eta.ravel(),
        flow.r_hat.ravel(), sigma3.ravel(), geometry["C_t"], wing, options, early_exit,
    )
    n_el = n_t * n_s
    counters = dict(
        iterations=iterations.reshape(P, n_el),
        not_converged=not_converged.reshape(P, n_el),
        limited=limited.reshape(P, n_el),
        degenerate=degenerate.reshape(P, n_el),
    )
    return a.reshape(shape), ap.reshape(shape), counters


@dataclass
class MomentumFlow:
    """The momentum model's induced flow of one pair (§6b): per annulus (P, S) unless noted."""

    v: np.ndarray  # induced velocity v_k, m/s (Eq. M-3), along t̂
    t_hat: np.ndarray  # (P, 3) unit direction in the earth frame (Eq. M-5)
    area: np.ndarray  # annulus area dA_k, m² (Eq. M-1)
    dw_y: np.ndarray  # (P, T, S) what it adds to w_y, w_z, m/s (Eq. M-6; with the forewing's wake, Eq. M-8)
    dw_z: np.ndarray
    counters: dict  # iterations, not_converged, limited, degenerate, each (P, S)


def momentum_induction(kin: PairKinematics, flow: FlowState, geometry: dict, wing: Wing, options: ModelOptions, *,
                       rho: float, speed: float, path, fore=None) -> MomentumFlow:
    """Stage 3 of the momentum model (§6b, Eqs. M-1..M-8): the induced velocity of every annulus of
    one pair from its cycle-mean momentum balance, solved by `momentum.solve_annuli`.

    fore: None, or (v_f (P, S), t̂_f (P, 3), m) of the forewing for a hindwing (Eq. M-8). With
    induced_flow other than momentum (and for any induced_flow, t̂ and dA for Eq. M-7) v = 0."""
    r, dr, r_hat = geometry["r"], geometry["dr"], geometry["r_hat"]
    beta = kin.parameters["beta"][:, 0]
    stroke = np.max(kin.phi, axis=1) - np.min(kin.phi, axis=1)  # the stroke angle swept over the grid (Eq. M-1)
    t_hat = momentum.induced_direction(beta, options.induced_direction)  # Eq. M-5
    area = momentum.annulus_areas(r, dr, stroke, options.disc_area)  # Eq. M-1
    shape = flow.v_y.shape
    if options.induced_flow != "momentum":
        zero = np.zeros(area.shape)
        return MomentumFlow(v=zero, t_hat=t_hat, area=area, dw_y=np.zeros(shape), dw_z=np.zeros(shape), counters={})
    c_eta, s_eta = flow.cos_eta, flow.sin_eta
    t_wing = _matvec(kin.Q, t_hat[:, None, :])  # t̂ in the wing frame (P, T, 3), Eq. M-6
    t_y, t_z = t_wing[..., 1:2], t_wing[..., 2:3]
    t_u = c_eta * t_y - s_eta * t_z  # rows 2, 3 of R_η Q t̂
    t_v = s_eta * t_y + c_eta * t_z
    air = np.broadcast_to(-speed * np.asarray(path, dtype=float), (shape[0], r.size, 3))  # V_a,k (P, S, 3), Eq. M-2
    wake_y, wake_z = np.zeros(shape), np.zeros(shape)
    if fore is not None:  # hindwing in the forewing's wake, Eq. M-8
        v_fore, t_fore, m = fore
        t_fore_wing = _matvec(kin.Q, t_fore[:, None, :])
        wake_y = m * v_fore[:, None, :] * t_fore_wing[..., 1:2]
        wake_z = m * v_fore[:, None, :] * t_fore_wing[..., 2:3]
        air = air - m * v_fore[:, :, None] * t_fore[:, None, :]
    air_sq = np.sum(air**2, axis=-1)
    air_dot_t = np.sum(air * t_hat[:, None, :], axis=-1)
    U = np.sqrt(cycle_mean(flow.v_y**2 + flow.v_z**2))  # RMS speed through still air (Eq. M-4)
    c = geometry["c"][None, None, :]
    deta = kin.deta[:, :, None]

    def blade_thrust(v_annulus, stride=1):  # cycle-mean blade-element force of each annulus along t̂ (Eq. M-2),
        k = slice(None, None, stride)  # over every stride-th step (the sub-grid's trapezoid: the coarse start)
        w_y = flow.v_y[:, k] + wake_y[:, k] + v_annulus[:, None, :] * t_y[:, k]  # Eq. M-6
        w_z = flow.v_z[:, k] + wake_z[:, k] + v_annulus[:, None, :] * t_z[:, k]
        u, v, alpha = blade_flow(w_y, w_z, c_eta[:, k], s_eta[:, k], flow.eta[:, k], options.angle_of_attack)
        F_y, F_z = aero_forces(u, v, alpha, c, deta[:, k], flow.a_u[:, k], flow.a_v[:, k], wing, geometry["C_t"], rho,
                               options)
        return N_WING * cycle_mean(F_y * t_u[:, k] + F_z * t_v[:, k]) * dr

    st = options.momentum
    v_annulus, iterations, converged = momentum.solve_annuli(
        blade_thrust, area, U, r_hat, air_sq, air_dot_t, rho, N_WING, options.tip_loss, st.tolerance,
        st.max_iterations, momentum.coarse_stride(shape[1]),
        momentum.balance_stride(shape[1], st.balance_min_intervals))  # Eq. M-3
    v_annulus = np.where(np.sum(area, axis=1, keepdims=True) > 0.0, v_annulus, np.nan)  # no disc swept: undefined
    counters = dict(iterations=iterations, not_converged=~converged, limited=np.zeros(area.shape, dtype=bool),
                    degenerate=np.zeros(area.shape, dtype=bool))
    return MomentumFlow(v=v_annulus, t_hat=t_hat, area=area, dw_y=wake_y + v_annulus[:, None, :] * t_y,
                        dw_z=wake_z + v_annulus[:, None, :] * t_z, counters=counters)


# ----------------------------------------------------------------------------------------------
# Element loads (§8), span sums, moments and power (§9, §10), cycle means (§11)


@dataclass
class ElementLoads:
    """Flow and loads per unit span of every element, blade frame, arrays (P, T, S) (§7, §8)."""

    u: np.ndarray  # blade-frame velocity with induction, m/s (Eq. 3-29 rotated by R_η)
    v: np.ndarray
    alpha: np.ndarray  # angle of attack, rad (§7)
    w_abs: np.ndarray  # |w|, m/s
    Fy_aero: np.ndarray  # aerodynamic force per unit span, N/m (Eqs. 3-13, 3-14, 3-16)
    Fz_aero: np.ndarray
    torque: np.ndarray  # pitching torque per unit span, N (Eq. 3-22)
    Fx_inertia: np.ndarray  # wing inertia per unit span, N/m (Eq. 3-15 or d'Alembert, NOTES 6)
    Fy_inertia: np.ndarray
    Fz_inertia: np.ndarray


def added_masses(c, thickness, rho):
    """m11 = ¼πρ b_t², m22 = ¼πρ c² (Eq. 3-18): the added masses of a plate of chord c and thickness b_t."""
    return 0.25 * math.pi * rho * thickness**2, 0.25 * math.pi * rho * c**2


def aero_forces(u, v, alpha, c, deta, a_u, a_v, wing: Wing, C_t, rho, options: ModelOptions):
    """Aerodynamic force per unit span in the blade frame (F_y, F_z): circulation (Eqs. 3-13, 3-17),
    added mass (Eqs. 3-14, 3-18) and viscous drag (Eqs. 3-16, 3-34), with the steady C_L, C_D of
    `force_coefficients` (the thesis's forms or another `coefficients` model)."""
    w_abs = np.sqrt(u**2 + v**2)
    m11, m22 = added_masses(c, wing.thickness, rho)  # Eq. 3-18
    CL, CD = force_coefficients(alpha, C_t, wing, options)  # Eqs. 3-33, 3-34 or the `coefficients` model
    if options.rotational_force == "thin_airfoil":  # Eq. 3-17 from thin-airfoil theory (docs/MODEL.md §8)
        lead = np.clip(-u / np.maximum(w_abs * ROTATION_EDGE_BAND, 1e-30), -1.0, 1.0)  # +1: leading edge first
        x_lead = 0.5 - (0.5 - wing.rotation_axis) * lead  # axis from the edge that leads (mid-chord at u = 0)
        Gamma_rot = -0.5 * (2.0 * math.pi * (0.75 - x_lead)) * deta * c**2  # dα/dη = +1: the sense of −½C_L|w|c
    elif options.rotational_force == "thesis_printed":
        Gamma_rot = 0.5 * wing.rotational_coefficient * deta * c**2  # Eq. 3-17 as printed
    else:
        raise ValueError(f"unknown rotational_force {options.rotational_force!r}")
    Gamma = -0.5 * CL * w_abs * c + Gamma_rot  # Eq. 3-17, C_t sin 2α -> C_L
    F_y = (
        -rho * v * Gamma  # Eq. 3-13 (circulation)
        + (m22 * v * deta - m11 * a_u)  # Eq. 3-14 (added mass)
        - 0.5 * rho * c * CD * w_abs * u  # Eq. 3-16 (viscous)
    )
    F_z = (
        rho * u * Gamma  # Eq. 3-13
        + (m11 * u * deta - m22 * a_v)  # Eq. 3-14
        - 0.5 * rho * c * CD * w_abs * v  # Eq. 3-16
    )
    return F_y, F_z


def element_loads(kin: PairKinematics, flow: FlowState, a, ap, geometry: dict, wing: Wing, options: ModelOptions,
                  rho: float, dw_y=0.0, dw_z=0.0) -> ElementLoads:
    """Stage 4 (§7, §8): induced velocity w (Eq. 3-29, Eq. 3-44 for the hindwing; the momentum
    model adds dw_y, dw_z instead, Eq. M-6, with a = a' = 0), α, and the forces per unit span
    (`aero_forces`), the pitching torque (Eq. 3-22) and the wing inertia (Eq. 3-15)."""
    w_y = flow.v_y * (1.0 - ap) + dw_y  # Eq. 3-29
    w_z = flow.v_z * (1.0 + a) + dw_z  # Eq. 3-29 (Eq. 3-44 for the hindwing)
    u, v, alpha = blade_flow(w_y, w_z, flow.cos_eta, flow.sin_eta, flow.eta, options.angle_of_attack)

    deta = kin.deta[:, :, None]
    ddeta = kin.ddeta[:, :, None]
    f = kin.parameters["f"][:, :, None]
    c = geometry["c"][None, None, :]
    w_abs = np.sqrt(u**2 + v**2)
    b_t = wing.thickness
    m11, m22 = added_masses(c, b_t, rho)  # Eq. 3-18
    I_a = math.pi * rho * (c**2 + b_t**2) ** 2 / 128.0  # Eq. 3-18
    Fy_aero, Fz_aero = aero_forces(u, v, alpha, c, deta, flow.a_u, flow.a_v, wing, geometry["C_t"], rho, options)
    torque = (
        (m11 - m22) * u * v
        - I_a * ddeta
        - math.pi / 16.0 * rho * c**4 * (wing.viscous_torque_mu1 * f + wing.viscous_torque_mu2 * np.abs(deta)) * deta
    )  # Eq. 3-22 with μ2|η̇|

    shape = u.shape
    mass_per_span = geometry["m_prime"][None, None, :]
    if options.wing_inertia == "eq_3_15":
        Fx_inertia = np.zeros(shape)
        Fy_inertia = mass_per_span * flow.v_flap * deta  # Eq. 3-15
        Fz_inertia = -mass_per_span * flow.u_flap * deta  # Eq. 3-15
    elif options.wing_inertia == "dalembert":
        Fx_inertia = np.broadcast_to(-mass_per_span * flow.r * flow.blade_acceleration_per_radius[..., 0:1], shape)  # −m' R_η Q a_e
        Fy_inertia = -mass_per_span * flow.a_u
        Fz_inertia = -mass_per_span * flow.a_v
    else:
        raise ValueError(f"unknown wing_inertia {options.wing_inertia!r}")
    return ElementLoads(u=u, v=v, alpha=alpha, w_abs=w_abs, Fy_aero=Fy_aero, Fz_aero=Fz_aero, torque=torque,
                        Fx_inertia=Fx_inertia, Fy_inertia=Fy_inertia, Fz_inertia=Fz_inertia)


@dataclass
class PairSums:
    """Span sums of one pair per time step, arrays (P, T) or (P, T, 3) (§9, §10)."""

    force_aero: np.ndarray  # (P, T, 3) one wing's aerodynamic force in the earth frame, N
    moment_aero: np.ndarray  # (P, T, 3) its moment about the root, stroke-plane frame, N m (Eq. 3-21)
    force_inertia: np.ndarray
    moment_inertia: np.ndarray
    torque: np.ndarray  # pitching torque summed over the span, N m (Eq. 3-22)
    blade_to_stroke: np.ndarray  # (P, T, 3, 3) Tᵀ R_ηᵀ
    lift_to_weight_t: np.ndarray  # this pair's share of L/W (Eq. 3-20, Eq. 3-48)
    thrust_to_weight_t: np.ndarray  # along the flight direction (Eq. 3-49)
    power_aero: np.ndarray  # signed power needed from the insect, W (Eq. 3-23)
    power_inertial: np.ndarray  # (Eq. 3-24)


def span_sums_and_power(kin: PairKinematics, flow: FlowState, loads: ElementLoads, geometry: dict, *, m_insect: float,
                        d_hat, options: ModelOptions) -> PairSums:
    """Stage 5 (§9, §10): element forces summed over the span (× dr) and rotated blade -> wing
    (R_ηᵀ) -> stroke plane (Tᵀ) -> earth (R_βᵀ); moments about the root (Eq. 3-21, NOTES 8);
    L/W and T/W per step (Eqs. 3-20, 3-48, 3-49); the power (Eqs. 3-23, 3-24, power_pairing,
    NOTES 5), signed (its treatment of negative values, negative_power, is in reduce_cycle).

    The rotations do not depend on the element, so Σ_k B F_k = B Σ_k F_k and
    Σ_k r_k e_s × (B F_k) = e_s × (B Σ_k r_k F_k)."""
    dr, r = geometry["dr"], flow.r
    torque_sum = np.sum(loads.torque, axis=2) * dr  # (P, T)
    blade_to_stroke = np.swapaxes(kin.T, -1, -2) @ np.swapaxes(kin.R_eta, -1, -2)
    stroke_to_earth = np.swapaxes(kin.R_beta, -1, -2)
    e_s = kin.span_stroke

    def sum_over_span(Fx, Fy, Fz):
        F_sum = np.stack([np.sum(Fx, axis=2), np.sum(Fy, axis=2), np.sum(Fz, axis=2)], -1) * dr
        rF_sum = np.stack([np.sum(Fx * r, axis=2), np.sum(Fy * r, axis=2), np.sum(Fz * r, axis=2)], -1) * dr
        F_stroke = _matvec(blade_to_stroke, F_sum)
        M_stroke = _cross(e_s, _matvec(blade_to_stroke, rF_sum))  # M = Σ r_k e_s × F_sp,k (Eq. 3-21, NOTES 8)
        return _matvec(stroke_to_earth, F_stroke), M_stroke

    F_aero, M_aero = sum_over_span(np.zeros(loads.u.shape), loads.Fy_aero, loads.Fz_aero)
    F_inertia, M_inertia = sum_over_span(loads.Fx_inertia, loads.Fy_inertia, loads.Fz_inertia)

    weight = m_insect * GRAVITY
    lift_to_weight_t = N_WING * (F_aero[..., 2] + F_inertia[..., 2]) / weight  # Eq. 3-20 (this pair's share of Eq. 3-48)
    thrust_to_weight_t = N_WING * _dot_direction(F_aero + F_inertia, d_hat) / weight  # along the flight direction (Eq. 3-49)

    # power needed from the insect (§10)
    deta, dtheta, dphi = kin.deta, kin.dtheta, kin.dphi
    if options.power_pairing == "thesis":
        power_aero = -N_WING * ((M_aero[..., 0] - torque_sum) * deta + M_aero[..., 1] * dtheta + M_aero[..., 2] * dphi)  # Eq. 3-23, M_x − dM_ADV (Eq. 3-21)
        power_inertial = -N_WING * (M_inertia[..., 0] * deta + M_inertia[..., 1] * dtheta + M_inertia[..., 2] * dphi)  # Eq. 3-24
    elif options.power_pairing == "rigid_body":
        omega_wing = kin.omega - deta[..., None] * e_s  # ω − η̇ e_s
        M_aero_rigid = M_aero - torque_sum[..., None] * e_s
        power_aero = -N_WING * np.sum(M_aero_rigid * omega_wing, axis=-1)
        power_inertial = -N_WING * np.sum(M_inertia * omega_wing, axis=-1)
    else:
        raise ValueError(f"unknown power_pairing {options.power_pairing!r}")
    return PairSums(force_aero=F_aero, moment_aero=M_aero, force_inertia=F_inertia, moment_inertia=M_inertia,
                    torque=torque_sum, blade_to_stroke=blade_to_stroke, lift_to_weight_t=lift_to_weight_t,
                    thrust_to_weight_t=thrust_to_weight_t, power_aero=power_aero, power_inertial=power_inertial)


def reduce_cycle(kin: PairKinematics, sums: PairSums, geometry: dict, *, m_insect: float, rho: float,
                 options: ModelOptions) -> dict:
    """Stage 6 (§11): this pair's cycle means over its own cycle, each (P,): L/W, T/W, the treated
    powers per body mass (negative_power, averaged by power_quadrature), and the numerators /
    denominator of the mean C_L, C_D (§11, §12)."""
    def treated_mean(power):
        return treated_cycle_mean(power, options.negative_power, options.power_quadrature)

    U_ref = cycle_mean(geometry["r2"] * np.linalg.norm(kin.span_earth_rate, axis=-1))  # mean |v_flap| at r2
    return dict(
        lift_to_weight=cycle_mean(sums.lift_to_weight_t),
        thrust_to_weight=cycle_mean(sums.thrust_to_weight_t),
        power_aero_per_kg=treated_mean(sums.power_aero) / m_insect,
        power_inertial_per_kg=treated_mean(sums.power_inertial) / m_insect,
        # the two elastic-storage limits of the total (§10): none (the summed power treated per
        # step) and perfect (negative work recovered: the cycle mean of the signed sum)
        power_total_zero_storage_per_kg=treated_mean(sums.power_aero + sums.power_inertial) / m_insect,
        power_total_perfect_storage_per_kg=cycle_mean(sums.power_aero + sums.power_inertial) / m_insect,
        lift_force_mean=N_WING * cycle_mean(sums.force_aero[..., 2]),  # numerator of the mean C_L (§11, §12)
        drag_force_mean=N_WING * cycle_mean(np.abs(sums.force_aero[..., 1])),  # numerator of the mean C_D
        q_ref=0.5 * rho * U_ref**2 * N_WING * geometry["S"],  # ½ρU_ref²·N_wing·S of this pair
    )


def aerodynamic_work_rate(kin: PairKinematics, flow: FlowState, loads: ElementLoads, sums: PairSums,
                          geometry: dict, *, m_insect: float):
    """Diagnostic (§10, NOTES 5), (P, T) per body mass: the work rate of the element forces at their
    own points, element by element (no moments), -N [Σ_k F_sp,k · v_sp,k + τ (η̇ − ω · e_s)];
    equals the rigid-body power."""
    shape = loads.u.shape
    F_element_stroke = _matvec(sums.blade_to_stroke[:, :, None],
                               np.stack([np.zeros(shape), loads.Fy_aero, loads.Fz_aero], -1)) * geometry["dr"]
    v_element_stroke = flow.r[..., None] * _matvec(kin.R_beta, kin.span_earth_rate)[:, :, None, :]
    work = np.sum(F_element_stroke * v_element_stroke, axis=(2, 3))
    return -N_WING * (work + sums.torque * (kin.deta - np.sum(kin.omega * kin.span_stroke, -1))) / m_insect


def _cross(a, b):
    return np.cross(a, b, axis=-1)


def _dot_direction(F, d_hat):
    """F · d̂ for a constant direction."""
    return F[..., 0] * d_hat[0] + F[..., 1] * d_hat[1] + F[..., 2] * d_hat[2]


# ----------------------------------------------------------------------------------------------
# The model: one wing pair (stages 1-6) and the insect (one pair or two in tandem)


def evaluate_pair(params14, wing: Wing, *, m_insect, speed, rho, d_hat, path, options: ModelOptions, n_s, n_t,
                  vz_factor=None, fore_wake=None, diagnostics=False, early_exit=True,
                  layout: PairLayout = PARAMETERS_14) -> dict:
    """One wing pair, §2-§11: params14 (P, 14) in SI, wing geometry and coefficients of this pair.

    Runs the stages kinematics -> flow_state -> induction -> element_loads -> span_sums_and_power
    -> reduce_cycle. vz_factor: None, or (P, n_t, n_s) multiplying the wing-frame normal velocity
    v_z before the induction and in the final w_z (hindwing in the forewing's slipstream, §12,
    Eq. 3-44). Returns a dict: per-pair cycle means (P,), signed histories (P, n_t), the final axial
    induction a (P, n_t, n_s), the induction counters (P, n_t·n_s; momentum: per annulus, (P, n_s)) and
    the 75 % element histories. fore_wake: None, or (v_f (P, n_s), t̂_f (P, 3), m), the forewing's
    induced flow for a hindwing of the momentum model (§6b, Eq. M-8).
    """
    geometry = wing_geometry(wing, n_s)
    if options.induced_flow == "momentum" and wing.translational_coefficient is None:
        geometry = dict(geometry, C_t=SECTION_LIFT_SLOPE / 2.0)  # Eq. M-0: the section slope pairs with the inflow
    kin = kinematics(params14, n_t, options, layout)
    flow = flow_state(kin, geometry, speed, path, vz_factor)
    a, ap, counters = induction(flow, geometry, wing, options, early_exit)
    mom = momentum_induction(kin, flow, geometry, wing, options, rho=rho, speed=speed, path=path, fore=fore_wake)
    counters = counters or mom.counters
    loads = element_loads(kin, flow, a, ap, geometry, wing, options, rho, mom.dw_y, mom.dw_z)
    sums = span_sums_and_power(kin, flow, loads, geometry, m_insect=m_insect, d_hat=d_hat, options=options)
    k75 = history_element(n_s)
    res = dict(
        t=kin.t,
        **reduce_cycle(kin, sums, geometry, m_insect=m_insect, rho=rho, options=options),
        lift_to_weight_t=sums.lift_to_weight_t,
        thrust_to_weight_t=sums.thrust_to_weight_t,
        power_aero=sums.power_aero,  # signed, before |·|
        power_inertial=sums.power_inertial,
        a_ind=a,
        alpha_75=loads.alpha[:, :, k75],
        w_rel_75=loads.w_abs[:, :, k75],
        axial_induction_75=a[:, :, k75],
        tangential_induction_75=ap[:, :, k75],
        tip_path=kin.span_earth,
        v_ind=mom.v,
        t_hat=mom.t_hat,
        disc_area=np.sum(mom.area, axis=1),
        induced_velocity=np.sum(mom.area * mom.v, axis=1) / np.sum(mom.area, axis=1),  # disc-area-weighted mean (§6b)
        force_aero_mean=N_WING * cycle_mean(sums.force_aero * np.array([0.0, 1.0, 1.0])),  # (P, 3) both wings (Eq. M-7)
        **counters,
    )
    if diagnostics:
        res["power_aero_work_rate_t"] = aerodynamic_work_rate(kin, flow, loads, sums, geometry, m_insect=m_insect)
    return res


def flight_direction(options: ModelOptions):
    """d̂, the unit flight direction in the earth frame of Eq. 3-12 (flight_direction, NOTES 4)."""
    if options.flight_direction == "-y":
        return np.array([0.0, -1.0, 0.0])
    if options.flight_direction == "+y":
        return np.array([0.0, 1.0, 0.0])
    raise ValueError(f"unknown flight_direction {options.flight_direction!r}")


def flight_path(options: ModelOptions, climb_angle: float = 0.0):
    """d̂_p = cos(γ) d̂ + sin(γ) ẑ, the unit direction of the flight path in the earth frame: the
    insect moves through the air with V d̂_p (Eq. 3-12 on a path climbing at γ; docs/MODEL.md 15).
    The thrust stays the force along d̂ (Eq. 3-49) and the lift the vertical force (Eq. 3-48)."""
    return np.cos(climb_angle) * flight_direction(options) + np.array([0.0, 0.0, np.sin(climb_angle)])


def pair_layouts(insect: Insect, layouts=None) -> tuple:
    """The layout of each pair's columns: the 14 parameters unless given (parameters.PairLayout)."""
    layouts = tuple(layouts) if layouts is not None else (PARAMETERS_14,) * len(insect.pairs)
    if len(layouts) != len(insect.pairs):
        raise ValueError(f"{len(layouts)} kinematics layouts for {len(insect.pairs)} wing pair(s)")
    return layouts


def _pair_columns(layouts) -> int:
    """Width of the parameter vector: the pairs' widths added (14 per pair for the thesis form, §1, §12)."""
    return sum(layout.width for layout in layouts)


def evaluate(params, insect: Insect, flight: FlightCondition, options: ModelOptions, resolution: Resolution, histories=False,
             diagnostics=False, early_exit=True, layouts=None) -> dict:
    """Cycle-averaged performance of P kinematic parameter sets (docs/MODEL.md).

    params: (P, 14) array for one wing pair, or (P, 28) for tandem wings (forewing columns 0..13,
    hindwing 14..27, §12), in SI (angles in rad, f in Hz), order of parameters.PARAMETERS per pair.
    Returns a dict of float64 arrays: OUTPUT_KEYS of shape (P,) (totals over the pairs) and
    PAIR_OUTPUT_KEYS of shape (P, n_pairs); with histories=True also HISTORY_KEYS, shape (P, n_t)
    ("tip_path": (P, n_t, 3); the 75 % element quantities, "time" and "tip_path" are those of the
    forewing, the L/W, T/W and power histories are totals over the pairs), and PAIR_HISTORY_KEYS,
    shape (P, n_t, n_pairs) ("tip_path_by_pair": (P, n_t, n_pairs, 3)).
    With diagnostics=True also "power_aero_work_rate_t" (P, n_t), summed over the pairs.
    early_exit=False solves the induced flow in the plain vectorised form (see solve_induction): same
    numbers, more work; for the bench's baseline.
    layouts: one parameters.PairLayout per pair (default: the 14 parameters); a pair's columns are
    its layout's vector (SI), the forewing's first.
    """
    params = np.atleast_2d(np.asarray(params, dtype=np.float64))
    wings = insect.pairs
    n_pairs = len(wings)
    layouts = pair_layouts(insect, layouts)
    n_cols = _pair_columns(layouts)
    if params.ndim != 2 or params.shape[1] != n_cols:
        raise ValueError(
            f"params must have {n_cols} columns ({', '.join(str(lay.width) for lay in layouts)} for the "
            f"{n_pairs} wing pair(s)), got shape {params.shape}"
        )
    n_s, n_t = int(resolution.span_elements), int(resolution.time_steps)
    if n_t < 3 or n_s < 1:
        raise ValueError("need at least 3 time steps and 1 span element")
    if float(options.pitch_phase_sign) not in (1.0, -1.0):
        raise ValueError("pitch_phase_sign must be +1 or -1")
    d_hat = flight_direction(options)  # the thrust's direction (Eq. 3-49)
    path = flight_path(options, float(flight.climb_angle))  # the insect's velocity is V d̂_p (Eq. 3-12)
    P = params.shape[0]
    common = dict(
        m_insect=insect.body_mass,
        speed=float(flight.speed),
        rho=float(flight.air_density),  # ρ of this flight condition
        d_hat=d_hat,
        path=path,
        options=options,
        n_s=n_s,
        n_t=n_t,
        diagnostics=diagnostics,
        early_exit=early_exit,
    )

    # --- forewing (or the only pair): §2-§11 as for a single wing (Eq. 3-43 is Eq. 3-29)
    width0 = layouts[0].width
    results = [evaluate_pair(params[:, 0:width0], wings[0], vz_factor=None, layout=layouts[0], **common)]

    # --- hindwing in the forewing's slipstream (§12, Eq. 3-44): v_z,h -> v_z,h (1 + a_f), element k of the
    # hindwing taking a_f of element k of the forewing (same r̂ = (k + ½)/n_s) at the same time index.
    # With induction off a_f = 0; with slipstream_coupling false the factor is 1 (None: no multiplication).
    # Momentum model (§6b, Eq. M-8): the hindwing's annulus k sits in the wake m v_f,k t̂_f of the forewing's annulus k.
    if n_pairs == 2:
        vz_factor = None
        fore_wake = None
        if options.induced_flow == "thesis" and options.slipstream_coupling:
            vz_factor = 1.0 + results[0]["a_ind"]  # (P, n_t, n_s)
        if options.induced_flow == "momentum" and options.slipstream_coupling:
            fore_wake = (results[0]["v_ind"], results[0]["t_hat"], float(options.momentum.wake_factor))
        results.append(evaluate_pair(params[:, width0:], wings[1], vz_factor=vz_factor, fore_wake=fore_wake,
                                     layout=layouts[1], **common))

    m_insect = insect.body_mass

    def by_pair(key):  # (P, n_pairs) or (P, n_t, n_pairs) ...: pairs on axis 1 for means, on axis 2 for histories
        return np.stack([res[key] for res in results], axis=1)

    def pair_sum(key):  # sum over the pairs, exact for one pair
        return np.sum(np.stack([res[key] for res in results], axis=0), axis=0)

    # --- totals (§11, §12): per-pair cycle means (each over its own cycle) added; Eqs. 3-48, 3-49 with W = m_insect g
    lift_by_pair = by_pair("lift_to_weight")
    thrust_by_pair = by_pair("thrust_to_weight")
    p_aero_by_pair = by_pair("power_aero_per_kg")  # P_aero treated (|·| or positive part) per pair
    p_iner_by_pair = by_pair("power_inertial_per_kg")
    p_aero = np.sum(p_aero_by_pair, axis=1)
    p_iner = np.sum(p_iner_by_pair, axis=1)
    # mean coefficients: summed forces over Σ_pairs ½ρU_ref,pair²·N_wing·S_pair (§12)
    cl = pair_sum("lift_force_mean") / pair_sum("q_ref")
    cd = pair_sum("drag_force_mean") / pair_sum("q_ref")

    # induction statistics over all element-steps (thesis, n_pairs·n_t·n_s per parameter set) or all annuli
    # (momentum, n_pairs·n_s) of all pairs
    if options.induced_flow != "off":
        iters = np.concatenate([res["iterations"] for res in results], axis=1)  # (P, n_pairs·n_t·n_s)
        ind_mean = iters.mean(axis=1).astype(np.float64)
        ind_max = iters.max(axis=1).astype(np.float64)
        ind_nc = np.concatenate([res["not_converged"] for res in results], axis=1).mean(axis=1)
        ind_lim = np.concatenate([res["limited"] for res in results], axis=1).mean(axis=1)
        ind_deg = np.concatenate([res["degenerate"] for res in results], axis=1).mean(axis=1)
    else:
        ind_mean = ind_max = ind_nc = ind_lim = ind_deg = np.zeros(P)

    out = {
        "lift_to_weight": np.sum(lift_by_pair, axis=1),
        "thrust_to_weight": np.sum(thrust_by_pair, axis=1),
        "power_aero_per_kg": p_aero,
        "power_inertial_per_kg": p_iner,
        "power_total_per_kg": p_aero + p_iner,  # Eq. 3-25
        "power_total_zero_storage_per_kg": pair_sum("power_total_zero_storage_per_kg"),  # each pair's own muscles
        "power_total_perfect_storage_per_kg": pair_sum("power_total_perfect_storage_per_kg"),
        "mean_lift_coefficient": cl,
        "mean_drag_coefficient": cd,
        "induction_mean_iterations": ind_mean,
        "induction_max_iterations": ind_max,
        "induction_not_converged_fraction": ind_nc,
        "induction_limited_fraction": ind_lim,
        "induction_degenerate_fraction": ind_deg,
    }
    # ideal induced power and k (§6b, Eq. M-7): the mean aerodynamic force of all pairs along the forewing's
    # t̂ over the larger pair disc
    thrust = np.sum(np.stack([np.sum(res["force_aero_mean"] * results[0]["t_hat"], axis=-1) for res in results]), axis=0)
    disc_by_pair = by_pair("disc_area")
    air = -common["speed"] * path  # V_a = −V d̂_p: Glauert's disc at the flight condition (Eq. M-7)
    p_ideal = momentum.ideal_induced_power(thrust, np.max(disc_by_pair, axis=1), common["rho"], air @ air,
                                           results[0]["t_hat"] @ air)
    out["ideal_induced_power_per_kg"] = p_ideal / m_insect
    out["induced_power_factor"] = induced_power_factor(p_aero * m_insect, p_ideal)
    out = {k: np.asarray(val, dtype=np.float64).reshape(P) for k, val in out.items()}
    out.update(
        lift_to_weight_by_pair=lift_by_pair,
        thrust_to_weight_by_pair=thrust_by_pair,
        power_aero_per_kg_by_pair=p_aero_by_pair,
        power_inertial_per_kg_by_pair=p_iner_by_pair,
        induced_velocity_by_pair=by_pair("induced_velocity"),
        disc_area_m2_by_pair=disc_by_pair,
    )
    for k in PAIR_OUTPUT_KEYS:
        out[k] = np.asarray(out[k], dtype=np.float64).reshape(P, n_pairs)

    if diagnostics:
        out["power_aero_work_rate_t"] = pair_sum("power_aero_work_rate_t")

    if histories:
        fore = results[0]
        out.update(
            time=np.array(fore["t"], dtype=np.float64),  # the forewing's time grid
            lift_to_weight_t=pair_sum("lift_to_weight_t"),
            thrust_to_weight_t=pair_sum("thrust_to_weight_t"),
            power_aero_t=pair_sum("power_aero") / m_insect,  # signed, summed over pairs before any |·|
            power_inertial_t=pair_sum("power_inertial") / m_insect,
            alpha_75=np.array(fore["alpha_75"]),
            w_rel_75=np.array(fore["w_rel_75"]),
            axial_induction_75=np.array(fore["axial_induction_75"]),
            tangential_induction_75=np.array(fore["tangential_induction_75"]),
            tip_path=np.array(fore["tip_path"]),
            alpha_75_by_pair=np.stack([res["alpha_75"] for res in results], axis=2),
            w_rel_75_by_pair=np.stack([res["w_rel_75"] for res in results], axis=2),
            axial_induction_75_by_pair=np.stack([res["axial_induction_75"] for res in results], axis=2),
            tangential_induction_75_by_pair=np.stack([res["tangential_induction_75"] for res in results], axis=2),
            tip_path_by_pair=np.stack([res["tip_path"] for res in results], axis=2),  # (P, n_t, n_pairs, 3)
            power_aero_t_by_pair=np.stack([res["power_aero"] / m_insect for res in results], axis=2),
            power_inertial_t_by_pair=np.stack([res["power_inertial"] / m_insect for res in results], axis=2),
            lift_to_weight_t_by_pair=np.stack([res["lift_to_weight_t"] for res in results], axis=2),
            induced_velocity_span_by_pair=np.stack([res["v_ind"] for res in results], axis=2),  # (P, n_s, n_pairs)
        )
    return out


