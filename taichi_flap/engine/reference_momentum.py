"""Momentum-consistent induced flow (docs/MODEL.md section 6b): the NumPy reference's solver.

Each wing pair is an actuator disc: the area its wings sweep (or the full disc), divided into one
annulus per span element. The induced velocity v_k of annulus k is one unknown, constant over the
cycle (the wake cannot follow each time step), additive, along a unit direction t̂ of the pair
(the wing moves through the air with V_e + v_k t̂). It balances the cycle-mean blade-element force
of the annulus along t̂ against the momentum flux through the annulus (Glauert's form, Eq. M-2),
reduced near the tip by Prandtl's factor (Eq. M-4).

The solve cannot fail (after Ning 2014's guaranteed-convergence BEM): the unknown is the inflow
angle φ_k = atan(v_k / U_k) in [−π/2, π/2] with U_k the element's RMS speed through still air, the
residual is normalised so that it is finite at both ends and has a known sign there (positive at
−π/2, negative at +π/2: a strong induced flow along ±t̂ makes a drag along it that no momentum
flux can balance). The bracket starts from the hover estimate of the no-inflow thrust (or reaches
to the end of known sign), and false position with the Anderson-Björck step keeps the root bracketed until the
bracket, or the step between two successive points, is narrower than the tolerance (that last
point is then the result, without a residual evaluation there). Every annulus converges; the count of those that did not within
`max_iterations` is reported (0 in every case measured).

Plain NumPy on arrays of any leading shape (P, S); the blade-element side is a callable supplied
by the reference (its own force formulas), so this module holds only the momentum side and the
root finder. The Taichi kernels implement the same formulas independently.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.options import MOMENTUM_BRACKET, STILL_ELEMENT_SPEED

# the ends of the bracket in the inflow angle: tan(±BRACKET) = ±6.4e5, far beyond any induced
# velocity the momentum balance can reach, yet finite, also in float32 (docs/MODEL.md section 6b)
BRACKET = MOMENTUM_BRACKET


def swept_angle(stroke_angle):
    """Φ, the stroke angle each wing sweeps in its stroke plane (max − min of φ over the cycle's
    time grid; 2 φ_m for the 14-parameter form), at most π (Eq. M-1)."""
    return np.minimum(np.abs(stroke_angle), math.pi)


def annulus_areas(r, dr, stroke_angle, disc_area):
    """Area of annulus k of one pair's disc (both wings), shape (P, S) (Eq. M-1); stroke_angle (P,).

    `swept`: each wing sweeps the sector Φ of the annulus, dA_k = 2 Φ r_k dr (Σ = Φ R², Ellington's
    disc); `full`: dA_k = 2π r_k dr (Σ = π R²)."""
    if disc_area == "swept":
        angle = swept_angle(np.asarray(stroke_angle, dtype=float))
    elif disc_area == "full":
        angle = np.full(np.shape(stroke_angle), math.pi)
    else:
        raise ValueError(f"unknown disc_area {disc_area!r}")
    return 2.0 * angle[:, None] * np.asarray(r)[None, :] * dr


def induced_direction(beta, direction):
    """Unit vector t̂ (earth frame) along which the wing moves through the air by v_k (Eq. M-5).

    `vertical`: t̂ = ẑ (the induced flow goes down, the wake of a hovering insect);
    `stroke_normal`: the stroke-plane normal R_βᵀ ẑ = (0, −sin β, cos β)."""
    beta = np.asarray(beta, dtype=float)
    if direction == "vertical":
        return np.stack([np.zeros_like(beta), np.zeros_like(beta), np.ones_like(beta)], -1)
    if direction == "stroke_normal":
        return np.stack([np.zeros_like(beta), -np.sin(beta), np.cos(beta)], -1)
    raise ValueError(f"unknown induced_direction {direction!r}")


def tip_loss_factor(r_hat, sin_psi, n_wing):
    """Prandtl's factor F = (2/π) acos(exp(−(N/2)(1 − r̂)/(r̂ |sin ψ|))) of the momentum model (Eq. M-4),
    ψ the annulus's inflow angle; 1 where sin ψ = 0. (The thesis's own tip loss F_m, Eqs. 3-37, 3-38,
    is reference.solve_induction's.)"""
    s = np.abs(sin_psi)
    with np.errstate(divide="ignore", over="ignore"):
        x = np.where(s > 0.0, 0.5 * n_wing * (1.0 - r_hat) / (r_hat * np.where(s > 0.0, s, 1.0)), np.inf)
    return 2.0 / math.pi * np.arccos(np.exp(-x))


def momentum_thrust(v, area, F, air_sq, air_dot_t, rho):
    """Momentum flux of an annulus along t̂: 2 ρ dA F v |V_a − v t̂| (Glauert, Eq. M-2).

    V_a is the air's velocity at the disc without this pair's own induction (−V d̂ in flight; the
    hindwing adds the forewing's wake), given by air_sq = |V_a|² and air_dot_t = V_a·t̂."""
    speed = np.sqrt(np.maximum(air_sq - 2.0 * v * air_dot_t + v * v, 0.0))
    return 2.0 * rho * area * F * v * speed


def solve_annuli(blade_thrust, area, U, r_hat, air_sq, air_dot_t, rho, n_wing, tip_loss, tolerance, max_iterations):
    """Induced velocity v of every annulus: blade_thrust(v) = momentum_thrust(v) (Eqs. M-2, M-3).

    blade_thrust: callable, v (P, S) -> cycle-mean blade-element force of each annulus along t̂ (N).
    area, U, air_sq, air_dot_t: (P, S); r_hat (S,). Returns v, the residual evaluations, converged (all (P, S));
    max_iterations bounds the Illinois steps after the 2-3 evaluations of the start.
    The unknown is the inflow angle ψ = atan(v/U) (not the stroke angle φ); the residual (Eq. M-3) is
    g(ψ) = [blade_thrust − momentum_thrust] cos²φ / (ρ dA U²), decreasing through its root.
    """
    U = np.maximum(U, STILL_ELEMENT_SPEED)  # a still element (no flapping, no flight) has v = 0 at the root of g

    def residual(psi):
        v = U * np.tan(psi)
        F = tip_loss_factor(r_hat, np.sin(psi), n_wing) if tip_loss else 1.0
        g = blade_thrust(v) - momentum_thrust(v, area, F, air_sq, air_dot_t, rho)
        return g * np.cos(psi) ** 2 / (rho * area * U * U)

    # Start (Eq. M-3): g(0) is the blade-element thrust at no inflow; the hover momentum balance with
    # that thrust and F = 1, v = sign(g0) U sqrt(|g0| / 2), usually lies beyond the root (the thrust
    # falls as v grows), so [0, psi_est] is a bracket; where it is not, the bracket is
    # [psi_est, ±BRACKET], whose end has the known sign.
    g0 = residual(np.zeros(U.shape))
    psi_est = np.arctan(np.sign(g0) * np.sqrt(0.5 * np.abs(g0)))
    g_est = residual(psi_est)
    beyond = np.sign(g_est) == -np.sign(g0)  # [0, psi_est] brackets the root
    far = np.where(g0 > 0.0, BRACKET, -BRACKET)
    need_end = ~beyond & (g0 != 0.0) & (g_est != 0.0)
    g_far = residual(np.where(need_end, far, 0.0))
    evaluations = 2 + need_end.astype(np.int64)
    # the bracket: b the most recent point, a the other end, g(a) and g(b) of opposite signs
    a, g_a = np.where(beyond, 0.0, far), np.where(beyond, g0, g_far)
    b, g_b = psi_est, g_est
    exact = (g0 == 0.0) | (g_est == 0.0)
    bracketed = exact | (np.sign(g_a) == -np.sign(g_b))
    x = np.where(g0 == 0.0, 0.0, psi_est)
    iterations = evaluations
    done = exact | ~bracketed  # without a sign change (never seen) the annulus is reported unconverged
    for _ in range(int(max_iterations)):
        if done.all():
            break
        act = ~done
        c = b - g_b * (b - a) / np.where(act, g_b - g_a, 1.0)  # false position (Eq. M-3)
        c = np.clip(c, np.minimum(a, b), np.maximum(a, b))
        # two successive points within the tolerance: c is the root, taken without evaluating g(c)
        # (its value could not change the result; one residual pass fewer per annulus)
        settled = act & (np.abs(c - b) <= tolerance)
        x = np.where(settled, c, x)
        done = done | settled
        act = act & ~settled
        if not act.any():
            break
        g_c = residual(np.where(act, c, 0.0))
        crossed = np.sign(g_c) == -np.sign(g_b)  # root between b and c: b becomes the other end
        # Anderson-Bjorck: where the other end is kept again, scale its residual by 1 - g_c/g_b (0.5 if <= 0)
        m = np.where(g_b != 0.0, 1.0 - g_c / np.where(g_b != 0.0, g_b, 1.0), 0.5)
        m = np.where(m > 0.0, m, 0.5)
        a = np.where(act & crossed, b, a)
        g_a = np.where(act, np.where(crossed, g_b, m * g_a), g_a)
        b, g_b = np.where(act, c, b), np.where(act, g_c, g_b)
        x = np.where(act, c, x)
        iterations = np.where(act, iterations + 1, iterations)
        done = done | (act & ((g_c == 0.0) | (np.abs(b - a) <= tolerance)))
    converged = done & bracketed
    return U * np.tan(x), iterations, converged


def ideal_induced_power(thrust, area, rho, air_sq=0.0, air_dot_t=0.0, iterations=200):
    """Ideal induced power of a uniformly loaded actuator disc of area A at the flight condition
    (Eq. M-7): P_ideal = T v with v the root of Glauert's balance T = 2 ρ A v |V_a − v t̂| (Eq. M-2
    with F = 1, one v over the disc; V_a the free stream at the disc, −V d̂, given by air_sq = |V_a|²,
    air_dot_t = V_a·t̂). In hover (V_a = 0) v = √(T/2ρA) and P_ideal = T^{3/2}/√(2ρA); 0 where T ≤ 0.

    v by bisection on [0, 2(|V_a·t̂| + √(T/2ρA))], where the balance's left side is below T at 0 and
    above it at the end (|V_a − v t̂| ≥ v − V_a·t̂ ≥ v/2 there): the smallest root where there are
    several (a descending disc). Vectorised; the bracket halves `iterations` times (to round-off)."""
    T = np.maximum(np.asarray(thrust, dtype=float), 0.0)
    area = np.asarray(area, dtype=float)
    air_sq = np.broadcast_to(np.asarray(air_sq, dtype=float), T.shape)
    air_dot_t = np.broadcast_to(np.asarray(air_dot_t, dtype=float), T.shape)
    v_hover = np.sqrt(T / (2.0 * rho * area))
    if not np.any(air_sq > 0.0):
        return T * v_hover  # hover: the closed form (T^{3/2}/√(2ρA))
    lo, hi = np.zeros(T.shape), 2.0 * (np.abs(air_dot_t) + v_hover)
    for _ in range(int(iterations)):
        mid = 0.5 * (lo + hi)
        below = momentum_thrust(mid, area, 1.0, air_sq, air_dot_t, rho) < T
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return T * 0.5 * (lo + hi)
