"""Momentum-consistent induced flow (docs/MODEL.md section 6b) in two kernels, run before the force
pass of `bemt.evaluate_swarm`:

1. `momentum_flow_state`, parallel over (particle x pair x time step): what the annulus balance
   needs of each step, per unit radius where it scales with r (wing-frame velocity, blade-frame
   acceleration, pitch) and the induced direction t̂ in the wing and blade frames (Eqs. M-5, M-6).
2. `momentum_solve`, parallel over (particle x block of LANES annuli): the bracketed solve of
   Eq. M-3 for the forewing's annuli k..k+LANES-1 and then the hindwing's same annuli in their
   wake (Eq. M-8); each residual is a cycle mean over the stored steps (Eq. M-2), one pass over
   the steps serving the LANES annuli (each lane follows the scalar solve exactly).

The force pass then takes v_k with everything else as for the other induced-flow readings.
Pure numerics; the layout of the state channels is bemt.M_*.
"""
import taichi as ti

from ..model.options import DISC_AREA_FULL, INDUCED_DIRECTION_STROKE_NORMAL, ON
from .bemt import (LANES, M_AU_R, M_AV_R, M_BETA, M_COS, M_DETA, M_ETA, M_FY, M_FZ, M_PHI, M_SIN, M_TU,
    M_TV, M_TY, M_TZ, M_VY_0, M_VY_R, M_VZ_0, M_VZ_R, O_ALPHA, O_COEFFICIENTS, O_TIPLOSS, PI,
    aero_blade_force, attack_terms, force_coefficients, earth_to_wing, lanes, pair_kinematics, read_flight,
    read_pair_parameters, read_readings, read_wing)

# Momentum settings passed to momentum_solve (mconsts)
MOMENTUM_CONSTANTS = ("wake_factor", "tolerance", "max_iterations", "disc_area", "induced_direction")
MC_WAKE, MC_TOL, MC_MAXIT, MC_DISC, MC_DIRECTION = range(len(MOMENTUM_CONSTANTS))
N_MCONSTS = len(MOMENTUM_CONSTANTS)
# the ends of the bracket in the inflow angle, (pi/2)(1 - 1e-6) (as taichi_flap.engine.reference_momentum.BRACKET;
# below pi/2 also in float32)
BRACKET = 0.5 * PI * (1.0 - 1e-6)


@ti.func
def induced_direction(beta, direction):
    """t̂ in the earth frame (Eq. M-5): vertical, or the stroke-plane normal (0, -sin b, cos b)."""
    t = ti.Vector([0.0, 0.0, 1.0])
    if direction == ti.static(INDUCED_DIRECTION_STROKE_NORMAL):
        t = ti.Vector([0.0, -ti.sin(beta), ti.cos(beta)])
    return t


@ti.kernel
def momentum_flow_state(params: ti.types.ndarray(), n_time: ti.i32, consts: ti.types.ndarray(),
                        opts: ti.types.ndarray(), direction: ti.i32, mstate: ti.types.ndarray(),
                        n_pairs: ti.template(), layouts: ti.types.ndarray(), fore_form: ti.template(),
                        hind_form: ti.template()):
    """mstate[p, w, i, :] of pair w at step i (bemt.MSTATE_CHANNELS), for any kinematics form of
    each pair (as bemt.evaluate_swarm). direction: the induced_direction code."""
    n_particles = params.shape[0]
    readings = read_readings(opts)
    for idx in range(n_particles * n_time):
        p = idx // n_time
        i = idx % n_time
        flight = read_flight(consts)
        fore_parameters, fore_series = read_pair_parameters(params, layouts, p, 0, fore_form)
        fore = pair_kinematics(fore_parameters, i, n_time, readings, flight, fore_form, params, fore_series)
        write_state(mstate, p, 0, i, fore, fore.beta, direction, readings)
        if ti.static(n_pairs == 2):
            hind_parameters, hind_series = read_pair_parameters(params, layouts, p, 1, hind_form)
            hind = pair_kinematics(hind_parameters, i, n_time, readings, flight, hind_form, params, hind_series)
            write_state(mstate, p, 1, i, hind, fore.beta, direction, readings)


@ti.func
def write_state(mstate: ti.template(), p, w, i, kin, fore_beta, direction, readings):
    """One pair's channels at step i: velocities per unit radius, pitch, t̂ (own and the forewing's,
    fore_beta) in the wing and blade frames (Eqs. M-5, M-6), phi and beta (Eq. M-1, M-5)."""
    Q = earth_to_wing(kin.phi, kin.theta, kin.beta, readings.frame_order)
    c_eta, s_eta = kin.cos_eta, kin.sin_eta
    t_w = Q @ induced_direction(kin.beta, direction)  # Eq. M-6
    t_fore = Q @ induced_direction(fore_beta, direction)  # the forewing's t̂ (Eq. M-8)
    mstate[p, w, i, M_VY_R] = kin.flap_velocity[1]
    mstate[p, w, i, M_VZ_R] = kin.flap_velocity[2]
    mstate[p, w, i, M_VY_0] = kin.flight_velocity[1]
    mstate[p, w, i, M_VZ_0] = kin.flight_velocity[2]
    mstate[p, w, i, M_COS] = c_eta
    mstate[p, w, i, M_SIN] = s_eta
    mstate[p, w, i, M_ETA] = kin.eta
    mstate[p, w, i, M_DETA] = kin.deta
    acc = kin.flap_acceleration
    mstate[p, w, i, M_AU_R] = c_eta * acc[1] - s_eta * acc[2]  # a_u / r (NOTES 7)
    mstate[p, w, i, M_AV_R] = s_eta * acc[1] + c_eta * acc[2]
    mstate[p, w, i, M_TY] = t_w[1]
    mstate[p, w, i, M_TZ] = t_w[2]
    mstate[p, w, i, M_TU] = c_eta * t_w[1] - s_eta * t_w[2]  # rows 2, 3 of R_eta Q t̂
    mstate[p, w, i, M_TV] = s_eta * t_w[1] + c_eta * t_w[2]
    mstate[p, w, i, M_FY] = t_fore[1]
    mstate[p, w, i, M_FZ] = t_fore[2]
    mstate[p, w, i, M_PHI] = kin.phi
    mstate[p, w, i, M_BETA] = kin.beta


@ti.func
def tip_loss_factor(r_hat, sin_phi, n_wing):
    """Prandtl's F of Eq. M-4; 1 where sin phi = 0."""
    F = 1.0
    s = ti.abs(sin_phi)
    if s > 0.0:
        F = 2.0 / PI * ti.acos(ti.exp(-0.5 * n_wing * (1.0 - r_hat) / (r_hat * s)))
    return F


@ti.func
def blade_thrust(mstate: ti.template(), p, w, n_time, rk, c, v, ext, wing, rho, n_wing, alpha_mode,
                 coefficients):
    """Cycle-mean blade-element force along t̂ of LANES annuli (radius rk, chord c, induced velocity
    v, forewing wake ext along the forewing's t̂: LANES-vectors), both wings (Eq. M-2). One pass over
    the stored steps serves all lanes; each lane's sum is the scalar one."""
    C_t, C_r = wing.translational_coefficient, wing.rotational_coefficient
    cd0, cd90 = wing.drag_coefficient_0, wing.drag_coefficient_90
    b_t = wing.thickness
    m11 = 0.25 * PI * rho * b_t * b_t  # Eq. 3-18
    acc = lanes(0.0)
    for i in range(n_time):
        vy_r, vz_r = mstate[p, w, i, M_VY_R], mstate[p, w, i, M_VZ_R]
        vy_0, vz_0 = mstate[p, w, i, M_VY_0], mstate[p, w, i, M_VZ_0]
        t_y, t_z = mstate[p, w, i, M_TY], mstate[p, w, i, M_TZ]
        f_y, f_z = mstate[p, w, i, M_FY], mstate[p, w, i, M_FZ]
        c_eta, s_eta, eta = mstate[p, w, i, M_COS], mstate[p, w, i, M_SIN], mstate[p, w, i, M_ETA]
        deta, au_r, av_r = mstate[p, w, i, M_DETA], mstate[p, w, i, M_AU_R], mstate[p, w, i, M_AV_R]
        t_u, t_v = mstate[p, w, i, M_TU], mstate[p, w, i, M_TV]
        weight = 1.0
        if i == 0 or i == n_time - 1:
            weight = 0.5  # trapezoidal cycle mean (docs/MODEL.md section 11)
        for l in ti.static(range(LANES)):
            w_y = rk[l] * vy_r + vy_0 + v[l] * t_y + ext[l] * f_y  # Eq. M-6
            w_z = rk[l] * vz_r + vz_0 + v[l] * t_z + ext[l] * f_z
            u = c_eta * w_y - s_eta * w_z
            vv = s_eta * w_y + c_eta * w_z
            sin2, cos_sq, sin_sq = attack_terms(u, vv, eta, w_y, w_z, alpha_mode)
            speed = ti.sqrt(u * u + vv * vv)
            m22 = 0.25 * PI * rho * c[l] * c[l]
            C_L, C_D = force_coefficients(u, vv, eta, w_y, w_z, sin2, cos_sq, sin_sq, C_t, cd0, cd90, alpha_mode,
                                          coefficients)  # Eqs. 3-33, 3-34 or the `coefficients` model
            F_y, F_z = aero_blade_force(u, vv, C_L, C_D, speed, c[l], deta, rk[l] * au_r, rk[l] * av_r, C_r,
                                        wing.rotational_coefficient_reversed, m11, m22, rho)
            acc[l] += weight * (F_y * t_u + F_z * t_v)
    return n_wing * wing.element_width * acc / (n_time - 1)


@ti.func
def annulus_residuals(mstate: ti.template(), p, w, n_time, rk, c, r_hat, area, U, air_sq, air_dot_t, ext, phi, wing,
                      rho, n_wing, alpha_mode, coefficients, with_tip_loss):
    """g(phi) of Eq. M-3 for LANES annuli: (T_BE - T_mom) cos^2 phi / (rho dA U^2), v = U tan phi."""
    v = lanes(0.0)
    for l in ti.static(range(LANES)):
        v[l] = U[l] * ti.tan(phi[l])
    t_be = blade_thrust(mstate, p, w, n_time, rk, c, v, ext, wing, rho, n_wing, alpha_mode, coefficients)
    g = lanes(0.0)
    for l in ti.static(range(LANES)):
        F = 1.0
        if with_tip_loss == ti.static(ON):
            F = tip_loss_factor(r_hat[l], ti.sin(phi[l]), n_wing)  # Eq. M-4
        speed = ti.sqrt(ti.max(air_sq[l] - 2.0 * v[l] * air_dot_t[l] + v[l] * v[l], 0.0))
        t_mom = 2.0 * rho * area[l] * F * v[l] * speed  # Eq. M-2
        g[l] = (t_be[l] - t_mom) * ti.cos(phi[l]) ** 2 / (rho * area[l] * U[l] * U[l])
    return g


# stages of one lane's solve (each lane follows taichi_flap.engine.reference_momentum.solve_annuli exactly)
AT_ZERO, AT_ESTIMATE, AT_END, STEPPING, FINISHED = range(5)


@ti.func
def solve_annuli(mstate: ti.template(), p, w, n_time, rk, c, r_hat, area, U, air_sq, air_dot_t, ext, valid, wing,
                 rho, n_wing, alpha_mode, coefficients, with_tip_loss, tol, max_iterations):
    """The bracketed solve of Eq. M-3 for LANES annuli at once: g(0); the hover estimate of the
    no-inflow thrust phi_est (and the end of known sign where [0, phi_est] does not bracket); then
    false position with the Anderson-Bjorck step until the bracket or two successive points are
    within tol. Every round evaluates each unfinished lane's next point in one pass over the steps
    (finished lanes are evaluated at phi = 0 and ignored). Returns v, evaluations, converged."""
    stage = lanes(AT_ZERO)
    phi = lanes(0.0)  # the point each lane evaluates in this round
    g0, phi_est, g_est, sign0 = lanes(0.0), lanes(0.0), lanes(0.0), lanes(0.0)
    a, g_a, b, g_b, x = lanes(0.0), lanes(0.0), lanes(0.0), lanes(0.0), lanes(0.0)
    evaluations, steps, converged = lanes(0), lanes(0), lanes(0)
    for l in ti.static(range(LANES)):
        if valid[l] == 0:
            stage[l] = FINISHED
    for _ in range(max_iterations + 3):
        g = annulus_residuals(mstate, p, w, n_time, rk, c, r_hat, area, U, air_sq, air_dot_t, ext, phi, wing, rho,
                              n_wing, alpha_mode, coefficients, with_tip_loss)
        n_open = 0
        for l in ti.static(range(LANES)):
            if stage[l] != FINISHED:
                evaluations[l] += 1
            if stage[l] == AT_ZERO:
                g0[l] = g[l]
                if g[l] > 0.0:
                    sign0[l] = 1.0
                elif g[l] < 0.0:
                    sign0[l] = -1.0
                phi_est[l] = ti.atan2(sign0[l] * ti.sqrt(0.5 * ti.abs(g[l])), 1.0)
                phi[l] = phi_est[l]
                stage[l] = AT_ESTIMATE
            elif stage[l] == AT_ESTIMATE:
                g_est[l] = g[l]
                a[l], g_a[l] = 0.0, g0[l]
                b[l], g_b[l] = phi_est[l], g_est[l]
                x[l] = phi_est[l]
                if g0[l] == 0.0:
                    x[l] = 0.0
                    converged[l] = 1
                    stage[l] = FINISHED
                elif g_est[l] == 0.0:
                    converged[l] = 1
                    stage[l] = FINISHED
                elif g_est[l] * g0[l] < 0.0:  # [0, phi_est] brackets the root
                    stage[l] = STEPPING
                else:  # to the end of known sign
                    a[l] = sign0[l] * BRACKET
                    phi[l] = a[l]
                    stage[l] = AT_END
            elif stage[l] == AT_END:
                g_a[l] = g[l]
                stage[l] = STEPPING
                if not (g_a[l] * g_b[l] < 0.0):
                    stage[l] = FINISHED  # no sign change (never seen): reported unconverged
            elif stage[l] == STEPPING:  # g is that of the point c = phi[l]
                cc, g_c = phi[l], g[l]
                steps[l] += 1
                if g_c * g_b[l] < 0.0:  # the root lies between b and c: b becomes the other end
                    a[l], g_a[l] = b[l], g_b[l]
                else:  # Anderson-Bjorck: the other end is kept again, its residual scaled
                    m = 0.5
                    if g_b[l] != 0.0:
                        m = 1.0 - g_c / g_b[l]
                    if m <= 0.0:
                        m = 0.5
                    g_a[l] *= m
                settled = ti.abs(cc - b[l]) <= tol  # two successive points within the tolerance
                b[l], g_b[l] = cc, g_c
                x[l] = cc
                if g_c == 0.0 or ti.abs(b[l] - a[l]) <= tol or settled:
                    converged[l] = 1
                    stage[l] = FINISHED
                elif steps[l] >= max_iterations:
                    stage[l] = FINISHED
            if stage[l] == STEPPING:  # the next false-position point (Eq. M-3)
                cn = b[l] - g_b[l] * (b[l] - a[l]) / (g_b[l] - g_a[l])
                phi[l] = ti.min(ti.max(cn, ti.min(a[l], b[l])), ti.max(a[l], b[l]))
            if stage[l] == FINISHED:
                phi[l] = 0.0
            else:
                n_open += 1
        if n_open == 0:
            break
    v = lanes(0.0)
    for l in ti.static(range(LANES)):
        v[l] = U[l] * ti.tan(x[l])
    return v, evaluations, converged


@ti.kernel
def momentum_solve(r: ti.types.ndarray(), chord: ti.types.ndarray(), mstate: ti.types.ndarray(), wing_consts: ti.types.ndarray(), consts: ti.types.ndarray(),
                   opts: ti.types.ndarray(), mconsts: ti.types.ndarray(), v_ind: ti.types.ndarray(),
                   iterations: ti.types.ndarray(), converged: ti.types.ndarray(), n_pairs: ti.template()):
    """v_ind[p, w, k] of every annulus (Eqs. M-1..M-8), LANES annuli per thread; the hindwing's
    annuli after the forewing's, at the same stations."""
    n_particles = mstate.shape[0]
    n_span = r.shape[1]
    n_time = mstate.shape[2]
    n_blocks = (n_span + LANES - 1) // LANES
    readings = read_readings(opts)
    for idx in range(n_particles * n_blocks):
        p = idx // n_blocks
        k0 = (idx % n_blocks) * LANES
        flight = read_flight(consts)
        rho, n_wing = flight.air_density, flight.wings_per_pair
        v_fore = lanes(0.0)
        t_fore = ti.Vector([0.0, 0.0, 1.0])
        for w in ti.static(range(n_pairs)):
            wing = read_wing(wing_consts, w)
            dr = wing.element_width
            t_hat = induced_direction(mstate[p, w, 0, M_BETA], mconsts[MC_DIRECTION])
            phi_low, phi_high = mstate[p, w, 0, M_PHI], mstate[p, w, 0, M_PHI]
            for i in range(n_time):
                phi_low = ti.min(phi_low, mstate[p, w, i, M_PHI])
                phi_high = ti.max(phi_high, mstate[p, w, i, M_PHI])
            sweep = ti.min(phi_high - phi_low, PI)  # the stroke angle Phi over the grid (Eq. M-1)
            if mconsts[MC_DISC] == ti.static(DISC_AREA_FULL):
                sweep = PI
            rk, c, r_hat, area, U = lanes(0.5 * dr), lanes(0.0), lanes(0.5), lanes(1.0), lanes(1.0)
            air_sq, air_dot_t, ext = lanes(0.0), lanes(0.0), lanes(0.0)
            valid = lanes(0)
            for l in ti.static(range(LANES)):
                k = k0 + l
                if k < n_span:
                    valid[l] = 1
                    rk[l] = r[w, k]
                    c[l] = chord[w, k]
                    r_hat[l] = rk[l] / wing.span
                    area[l] = 2.0 * sweep * rk[l] * dr
                    air = ti.Vector([0.0, -readings.direction_sign() * flight.flight_speed, 0.0])  # V_a = -V d̂ (Eq. M-2)
                    if ti.static(w == 1):
                        if readings.slipstream_coupling == ti.static(ON):
                            ext[l] = mconsts[MC_WAKE] * v_fore[l]  # Eq. M-8
                            air -= ext[l] * t_fore
                    air_sq[l] = air.dot(air)
                    air_dot_t[l] = air.dot(t_hat)
            U2 = lanes(0.0)  # RMS speed through still air (Eq. M-4)
            for i in range(n_time):
                weight = 1.0
                if i == 0 or i == n_time - 1:
                    weight = 0.5
                for l in ti.static(range(LANES)):
                    v_y = rk[l] * mstate[p, w, i, M_VY_R] + mstate[p, w, i, M_VY_0]
                    v_z = rk[l] * mstate[p, w, i, M_VZ_R] + mstate[p, w, i, M_VZ_0]
                    U2[l] += weight * (v_y * v_y + v_z * v_z)
            for l in ti.static(range(LANES)):
                U[l] = ti.max(ti.sqrt(U2[l] / (n_time - 1)), 1e-12)
            v, evaluations, conv = solve_annuli(mstate, p, w, n_time, rk, c, r_hat, area, U, air_sq, air_dot_t, ext,
                                                valid, wing, rho, n_wing, opts[O_ALPHA], opts[O_COEFFICIENTS],
                                                opts[O_TIPLOSS], mconsts[MC_TOL], ti.cast(mconsts[MC_MAXIT], ti.i32))
            for l in ti.static(range(LANES)):
                k = k0 + l
                if k < n_span:
                    v_ind[p, w, k] = v[l]
                    iterations[p, w, k] = evaluations[l]
                    converged[p, w, k] = conv[l]
            v_fore = v
            t_fore = t_hat
