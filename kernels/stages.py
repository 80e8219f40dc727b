"""Stage kernels for the microbenchmarks: each runs a prefix of `evaluate_swarm`'s work with the
same `ti.func`s, so the cost of a stage is the difference between consecutive prefixes.

They write one checksum per (particle, step), so the compiler cannot drop the work."""
import taichi as ti

from .bemt import (C_A0, C_ALIM, C_FLOOR, C_NWING, C_SPEED, C_TOL, LANES, O_ALPHA, O_DERIV, O_DIRECTION,
                   O_FRAME, O_MAXIT, O_PITCHSIGN, O_TIPLOSS, W_CD0, W_CD90, W_CT, W_SPAN, element_lanes, lanes,
                   pair_flow_state, solve_induction, step_kinematics)


@ti.kernel
def kinematics_only(params: ti.types.ndarray(), n_time: ti.i32, opts: ti.types.ndarray(),
                    out: ti.types.ndarray()):
    """Angles, finite-difference (or exact) rates and span-vector derivatives per time step."""
    n_particles = params.shape[0]
    for idx in range(n_particles * n_time):
        p = idx // n_time
        i = idx % n_time
        prm = ti.Vector([params[p, j] for j in ti.static(range(14))])
        phi, theta, eta, dphi, dtheta, deta, ddeta, e_hat, de, dde = step_kinematics(
            prm, i, n_time, opts[O_FRAME], 1.0 * opts[O_PITCHSIGN], opts[O_DERIV])
        out[p, i] = phi + theta + eta + dphi + dtheta + deta + ddeta + e_hat.sum() + de.sum() + dde.sum()


@ti.kernel
def kinematics_and_induction(params: ti.types.ndarray(), r: ti.types.ndarray(), chord: ti.types.ndarray(),
                             n_time: ti.i32, wing_consts: ti.types.ndarray(), consts: ti.types.ndarray(),
                             opts: ti.types.ndarray(), out: ti.types.ndarray()):
    """Kinematics plus the induction solve of every element of the first pair (no forces)."""
    n_particles = params.shape[0]
    n_span = r.shape[1]
    for idx in range(n_particles * n_time):
        p = idx // n_time
        i = idx % n_time
        prm = ti.Vector([params[p, j] for j in ti.static(range(14))])
        direction = -1.0
        if opts[O_DIRECTION] == 1:
            direction = 1.0
        q_de, q_dde, q_vf, eta, deta, ddeta = pair_flow_state(
            prm, i, n_time, opts[O_FRAME], 1.0 * opts[O_PITCHSIGN], opts[O_DERIV], consts[C_SPEED], direction)
        c_eta, s_eta = ti.cos(eta), ti.sin(eta)
        acc = 0.0
        ones = lanes(1.0)
        for kb in range((n_span + LANES - 1) // LANES):
            v_y, v_z, r_hat, sigma, valid = element_lanes(r, chord, 0, kb * LANES, n_span, ones, q_de, q_vf,
                                                          wing_consts[0, W_SPAN], consts[C_NWING])
            a, ap, it, conv, lim, deg, sw = solve_induction(
                v_y, v_z, valid, c_eta, s_eta, eta, r_hat, sigma, wing_consts[0, W_CT], wing_consts[0, W_CD0],
                wing_consts[0, W_CD90], consts[C_NWING], consts[C_TOL], consts[C_FLOOR], consts[C_A0],
                consts[C_ALIM], opts[O_MAXIT], opts[O_TIPLOSS], opts[O_ALPHA])
            acc += (a + ap).sum()
        out[p, i] = acc
