"""Quasi-steady blade-element-momentum model of one or two wing pairs (hawk moth; dragonfly fore-
and hindwing in tandem), for a whole swarm in one launch.

Reads top-down: the layouts of the arrays, the structs the `ti.func`s pass around, the helpers
(one formula each), then `evaluate_swarm`, parallel over (particle x time step) with the span
elements and the induction solve in registers, LANES elements at a time (forewing elements
k..k+LANES-1, then the same hindwing elements, which take the forewing's axial induction at the
same stations, Eq. 3-44), then `reduce_cycle`, which averages each particle's time steps in a fixed
order (deterministic). The pair count, each pair's kinematics form and every option are run-time
values (the rows and codes of `layouts` and `opts`, compared with named codes): the pairs run
through one copy of the code in a run-time loop, so that every case, one pair or two, any form
and option, launches the same compiled kernel (docs/PERFORMANCE.md, time to first result).
The contract is docs/MODEL.md; equation numbers are those of the thesis.

The option codes of taichi_flap/model/options.py (packed by the engine in the order OPTION_SLOTS) arrive
in `opts` and are compared with its named codes under `ti.static`; the per-pair constants arrive
in `wing_consts` (one row per pair, WING_CONSTANTS), the rest in `consts` (FLIGHT_CONSTANTS, then
INDUCTION_CONSTANTS).

The structs are declared with the default float type of `ti.init` (REAL), so this module must be
imported after `ti.init` (the engine does so and checks REAL).
"""
from collections import namedtuple

import taichi as ti

from ..model.options import (ANGLE_OF_ATTACK_PRINTED, COEFFICIENT_TABLE_MAX_ROWS,
    COEFFICIENTS_DICKINSON_1999, COEFFICIENTS_ROBOFLY_DEINDUCED, COEFFICIENTS_SINUSOIDAL, COEFFICIENTS_TABLE,
    COEFFICIENTS_THESIS,
    ROBOFLY_DEINDUCED_DRAG, ROBOFLY_DEINDUCED_DRAG_COS, ROBOFLY_DEINDUCED_DRAG_SIN, ROBOFLY_DEINDUCED_LIFT,
    ROBOFLY_DEINDUCED_SMOOTHING_SQ,
    DERIVATIVES_FINITE_DIFFERENCE, DICKINSON_1999_DRAG, DICKINSON_1999_LIFT, FLIGHT_DIRECTION_PLUS_Y,
    FRAME_ORDER_PRINTED, INDUCED_FLOW_MOMENTUM, INDUCED_FLOW_THESIS, NEGATIVE_POWER_POSITIVE_PART, ON,
    POWER_PAIRING_RIGID_BODY, POWER_QUADRATURE_TRAPEZOID, SINUSOIDAL_DRAG, SINUSOIDAL_LIFT, WING_INERTIA_EQ_3_15)
from ..model.parameters import (I_FLAPPING_AMPLITUDE, I_FLAPPING_MULTIPLIER_N, I_FLAPPING_OFFSET,
    I_FLAPPING_PHASE, I_FREQUENCY, I_PITCHING_AMPLITUDE, I_PITCHING_OFFSET, I_PITCHING_PHASE,
    I_PITCHING_SHAPE_C_ETA, I_STROKE_PLANE, I_WEAVING_AMPLITUDE, I_WEAVING_OFFSET, I_WEAVING_PHASE,
    I_WEAVING_SHAPE_K, N_PARAMETERS, FORM_FOURIER)
from ..model.options import ROTATION_EDGE_BAND

MAX_PAIRS = 2
# ---------------------------------------------------------------- array layouts (sizes derived)
# Each layout is declared once, here, as its names in order: the structs below are built from these
# tuples (`layout_struct`), the readers and writers loop over them under `ti.static`, and the engine
# packs its arrays by name. The index constants are only for the single channels read by index.
# wing_consts: one row per wing pair
WING_CONSTANTS = ("span",
                  "translational_coefficient",  # C_t of Eq. 3-33 (Eq. 3-19 or M-0)
                  "drag_coefficient_0", "drag_coefficient_90",
                  "rotational_coefficient",  # C_r of Eq. 3-17
                  "viscous_torque_mu1", "viscous_torque_mu2", "thickness", "radius_of_gyration",
                  "element_width",  # dr
                  "rotational_coefficient_reversed",  # K of Eq. 3-17 where u > 0 (the trailing edge leads)
                  # span sums of the element terms that are a station constant times a step value
                  # (the engine sums them over the same stations as the element loop): the inertial
                  # force and its moment (Eq. 3-15: m' r dr and m' r^2 dr) and Eq. 3-22's pitch
                  # inertia (pi rho (c^2 + b^2)^2 / 128 dr) and viscous torque (pi rho c^4 / 16 dr)
                  "mass_moment_1", "mass_moment_2", "pitch_inertia_sum", "viscous_torque_sum")
N_WING_CONSTS = len(WING_CONSTANTS)
# consts: the flight constants, then the induction solve's
FLIGHT_CONSTANTS = ("air_density",
                    "horizontal_speed", "vertical_speed",  # V cos(gamma), V sin(gamma): the path's components (Eq. 3-12)
                    "body_mass", "gravity",
                    "wings_per_pair")  # N_wing
INDUCTION_CONSTANTS = ("tolerance", "tolerance_floor", "initial", "limit")  # 3.2.3: tolerance (floor), start, limiter
N_FLIGHT_CONSTS = len(FLIGHT_CONSTANTS)
N_CONSTS = len(FLIGHT_CONSTANTS) + len(INDUCTION_CONSTANTS)
# opts: the code of each option in OPTION_SLOTS (names of taichi_flap/model/options.py), then RUN_SLOTS
OPTION_SLOTS = ("induced_flow", "tip_loss", "frame_order", "angle_of_attack", "flight_direction",
                "power_pairing", "wing_inertia",
                "pitch_phase_sign",  # the code is the sign, +1 or -1
                "derivatives", "slipstream_coupling",
                "coefficients")  # the steady C_L, C_D model (force_coefficients)
RUN_SLOTS = ("max_iterations", "history", "k75")  # induction sweeps, histories on (1/0), 75 % element
O_MAXIT, O_HISTORY, O_K75 = range(len(OPTION_SLOTS), len(OPTION_SLOTS) + len(RUN_SLOTS))
N_OPTS = len(OPTION_SLOTS) + len(RUN_SLOTS)
# steps, per (particle, step): the pair channels of each pair (pair w at offset PAIR_STRIDE * w) ...
PAIR_CHANNELS = ("lift_to_weight", "thrust_to_weight", "power_aero_per_kg", "power_inertial_per_kg",
                 "lift_force_aero", "drag_force_aero", "reference_speed",
                 "side_force_aero")  # signed N_wing F_y of the aerodynamic force, earth frame (Eq. M-7)
P_LIFT, P_THRUST, P_PAERO, P_PINER, P_FZAERO, P_FYAERO, P_UREF, P_FYSIGNED = range(len(PAIR_CHANNELS))
PAIR_STRIDE = len(PAIR_CHANNELS)
N_PAIR_CHANNELS = MAX_PAIRS * PAIR_STRIDE
# ... then the induction counters of all pairs together (same order in the reduced channels)
COUNTERS = ("iterations", "max_iterations", "not_converged", "limited", "degenerate", "sweeps")
N_COUNTERS = len(COUNTERS)
S_ITER, S_MAXIT, S_NOTCONV, S_LIMITED, S_DEGEN, S_SWEEPS = range(N_PAIR_CHANNELS, N_PAIR_CHANNELS + N_COUNTERS)
N_STEP = N_PAIR_CHANNELS + N_COUNTERS
# reduced, per particle: cycle means of the pair channels (power |.| or positive part), then counters
R_ITER, R_MAXIT, R_NOTCONV, R_LIMITED, R_DEGEN, R_SWEEPS = range(N_PAIR_CHANNELS, N_PAIR_CHANNELS + N_COUNTERS)
N_REDUCED = N_PAIR_CHANNELS + N_COUNTERS
# history of particle 0, per step: HIST_STRIDE channels per pair
HIST_CHANNELS = ("alpha", "w_rel", "a", "a_prime", "tip_x", "tip_y", "tip_z", "phi", "theta", "eta", "psi")
H_ALPHA, H_WREL, H_A, H_AP, H_TIPX, H_TIPY, H_TIPZ, H_PHI, H_THETA, H_ETA, H_PSI = range(len(HIST_CHANNELS))
HIST_STRIDE = len(HIST_CHANNELS)
N_HIST = MAX_PAIRS * HIST_STRIDE
# momentum model (docs/MODEL.md 6b): per (particle, pair, step) state written by kernels/momentum.py
# `momentum_flow_state` (per unit radius where it scales with r); the force pass reads the wing-frame
# induced directions from it. phi and beta are the stroke and stroke-plane angles.
MSTATE_CHANNELS = ("v_y_per_r", "v_z_per_r", "v_y_flight", "v_z_flight", "cos_eta", "sin_eta", "eta", "deta",
                   "a_u_per_r", "a_v_per_r", "t_y", "t_z", "t_u", "t_v", "fore_t_y", "fore_t_z", "phi", "beta")
(M_VY_R, M_VZ_R, M_VY_0, M_VZ_0, M_COS, M_SIN, M_ETA, M_DETA, M_AU_R, M_AV_R, M_TY, M_TZ, M_TU, M_TV, M_FY,
 M_FZ, M_PHI, M_BETA) = range(len(MSTATE_CHANNELS))
N_MSTATE = len(MSTATE_CHANNELS)
# every pair's kinematics at every step (PairKinematics, its vectors by component), computed once per
# evaluation by kernels/momentum.py `momentum_flow_state` and read by `evaluate_swarm`
KINEMATICS_SCALARS = ("frequency", "beta", "phi", "theta", "eta", "dphi", "dtheta", "deta", "ddeta", "cos_eta",
                      "sin_eta")
KINEMATICS_VECTORS = ("e_hat", "span_velocity", "span_acceleration", "flap_velocity", "flap_acceleration",
                      "flight_velocity")
N_KINEMATICS_SCALARS = len(KINEMATICS_SCALARS)
N_KSTATE = N_KINEMATICS_SCALARS + 3 * len(KINEMATICS_VECTORS)

# layouts: one row per wing pair, the pair's kinematics form (parameters.PairLayout): the column of its
# first parameter in `params`, for a Fourier series the harmonics of phi, theta, eta, and the form's
# code (parameters.FORMS; a run-time value, like the option codes)
LAYOUT_FIELDS = ("column", "weaving_harmonics", "flapping_harmonics", "pitching_harmonics", "form")
L_COLUMN, L_NPHI, L_NTHETA, L_NETA, L_FORM = range(len(LAYOUT_FIELDS))
N_LAYOUT = len(LAYOUT_FIELDS)

PI = 3.141592653589793
# span elements solved together by solve_induction (interleaved dependency chains; 4 was the fastest
# of 2, 3, 4, 5, 6, 8 and 10 lanes on the 2-core machine, docs/PERFORMANCE.md)
LANES = 4

# ---------------------------------------------------------------- structs
REAL = ti.lang.impl.get_runtime().default_fp  # f64 or f32, as ti.init chose (read at import)
vec3 = ti.types.vector(3, REAL)
lanes_real = ti.types.vector(LANES, REAL)
lanes_int = ti.types.vector(LANES, ti.i32)


def layout_struct(name, names, dtype, doc, extra=None, methods=None):
    """A ti.dataclass with one `dtype` member per name of a layout tuple, in the tuple's order (so
    that the positional constructor reads an array row in that order), then the `extra` members;
    `methods`: ti.funcs by name."""
    namespace = {"__annotations__": {**dict.fromkeys(names, dtype), **(extra or {})}, "__doc__": doc}
    namespace.update(methods or {})
    return ti.dataclass(type(name, (), namespace))


@ti.func
def _direction_sign(self):
    """+1 for flight along +y of the earth frame, -1 along -y (Eq. 3-12)."""
    direction = -1.0
    if self.flight_direction == ti.static(FLIGHT_DIRECTION_PLUS_Y):
        direction = 1.0
    return direction


@ti.func
def _pitch_sign(self):
    return 1.0 * self.pitch_phase_sign


@ti.func
def _weight(self):
    return self.body_mass * self.gravity


Readings = layout_struct("Readings", OPTION_SLOTS, ti.i32, "The option codes (taichi_flap/model/options.py) of one run.",
                         methods=dict(direction_sign=_direction_sign, pitch_sign=_pitch_sign))
FlightConstants = layout_struct("FlightConstants", FLIGHT_CONSTANTS, REAL, "The flight constants of one run.",
                                methods=dict(weight=_weight))
InductionSettings = layout_struct(
    "InductionSettings", INDUCTION_CONSTANTS, REAL,
    "The fixed-point iteration of 3.2.3: relative tolerance (with its floor), start, limiter; sweeps.",
    extra=dict(max_iterations=ti.i32))
WingConstants = layout_struct("WingConstants", WING_CONSTANTS, REAL, "One wing pair's constants (WING_CONSTANTS).")
StepResults = layout_struct("StepResults", PAIR_CHANNELS, REAL, "One pair's per-step channels (PAIR_CHANNELS).")
InductionCounts = layout_struct("InductionCounts", COUNTERS, ti.i32,
                                "The induction counters of one step, all pairs (COUNTERS).")
MomentumState = layout_struct("MomentumState", MSTATE_CHANNELS, REAL,
                              "One pair's momentum-model state at one step (MSTATE_CHANNELS).")


@ti.dataclass
class PairKinematics:
    """One wing pair at one time step: angles and rates (Eqs. 3-4..3-11), the span vector and its
    derivatives (earth frame), the rotations, and what the element loop needs in the wing frame."""
    frequency: REAL
    beta: REAL  # stroke-plane angle
    phi: REAL
    theta: REAL
    eta: REAL
    dphi: REAL
    dtheta: REAL
    deta: REAL
    ddeta: REAL
    cos_eta: REAL
    sin_eta: REAL
    e_hat: vec3  # unit span vector, earth frame
    span_velocity: vec3  # d e_hat / dt, earth frame
    span_acceleration: vec3  # d2 e_hat / dt2, earth frame
    flap_velocity: vec3  # flapping velocity per unit radius, wing frame
    flap_acceleration: vec3  # flapping acceleration per unit radius, wing frame
    flight_velocity: vec3  # flight velocity, wing frame (Eq. 3-12)


# the kinematics channels are PairKinematics's fields in their order (read_kinematics builds it by position)
assert tuple(PairKinematics.members) == KINEMATICS_SCALARS + KINEMATICS_VECTORS, tuple(PairKinematics.members)


@ti.dataclass
class SpanSums:
    """Span integrals of one pair at one step (wing frame, x dr)."""
    aero_force: vec3
    aero_force_moment: vec3  # sum of r F_aero: the root moment is e_hat x this (Eq. 3-21)
    inertial_force: vec3
    inertial_force_moment: vec3  # sum of r F_inertial
    pitching_torque: REAL  # Eq. 3-22


@ti.dataclass
class ElementLanes:
    """Flow of LANES span elements (wing frame): v_y, v_z, r/R, solidity and which lanes hold one."""
    v_y: lanes_real
    v_z: lanes_real
    r_hat: lanes_real
    sigma: lanes_real
    valid: lanes_int


@ti.dataclass
class InductionLanes:
    """Result of the induction solve per lane: a, a', the counters of COUNTERS except the maximum."""
    a: lanes_real
    a_prime: lanes_real
    iterations: lanes_int
    converged: lanes_int
    limited: lanes_int
    degenerate: lanes_int
    sweeps: lanes_int


@ti.dataclass
class BladeFlow:
    """The flow at one element-step: blade frame (u, v), wing frame (w_y, w_z), and the pitch eta
    (the printed alpha = eta - psi needs it)."""
    u: REAL
    v: REAL
    w_y: REAL
    w_z: REAL
    eta: REAL


# compile-time groupings of kernel arguments (passed to ti.funcs as templates)
Stations = namedtuple("Stations", "r chord")  # (n_pairs, n_span) each
Recording = namedtuple("Recording", "history k75")  # the history array of particle 0 and its 75 % element


@ti.dataclass
class SeriesLayout:
    """Where one pair's Fourier series sit in `params` (form fourier / time_series): particle p,
    the column of each angle's x0 ([x0, a1, b1, ..., an, bn] follow) and its number of harmonics."""
    p: ti.i32
    weaving_column: ti.i32
    flapping_column: ti.i32
    pitching_column: ti.i32
    weaving_harmonics: ti.i32
    flapping_harmonics: ti.i32
    pitching_harmonics: ti.i32


@ti.func
def read_readings(opts: ti.template()):
    return Readings(*[opts[j] for j in ti.static(range(len(OPTION_SLOTS)))])


@ti.func
def read_flight(consts: ti.template()):
    return FlightConstants(*[consts[j] for j in ti.static(range(N_FLIGHT_CONSTS))])


@ti.func
def read_induction(consts: ti.template(), opts: ti.template()):
    return InductionSettings(*[consts[N_FLIGHT_CONSTS + j] for j in ti.static(range(len(INDUCTION_CONSTANTS)))],
                             opts[O_MAXIT])


@ti.func
def read_wing(wing_consts: ti.template(), pair):
    return WingConstants(*[wing_consts[pair, j] for j in ti.static(range(N_WING_CONSTS))])


@ti.func
def read_state(mstate: ti.template(), p, w, i):
    return MomentumState(*[mstate[p, w, i, j] for j in ti.static(range(N_MSTATE))])


@ti.func
def write_state_channels(mstate: ti.template(), p, w, i, state):
    for j in ti.static(range(N_MSTATE)):
        mstate[p, w, i, j] = state[MSTATE_CHANNELS[j]]


@ti.func
def write_kinematics(kstate: ti.template(), p, w, i, kin):
    """Pair w's PairKinematics at step i into kstate[p, w, i, :] (KINEMATICS_SCALARS, then each of
    KINEMATICS_VECTORS by component)."""
    for j in ti.static(range(len(KINEMATICS_SCALARS))):
        kstate[p, w, i, j] = kin[KINEMATICS_SCALARS[j]]
    for j in ti.static(range(len(KINEMATICS_VECTORS))):
        vector = kin[KINEMATICS_VECTORS[j]]
        for d in ti.static(range(3)):
            kstate[p, w, i, N_KINEMATICS_SCALARS + 3 * j + d] = vector[d]


@ti.func
def read_kinematics(kstate: ti.template(), p, w, i):
    """The PairKinematics that write_kinematics stored (the same values, bit for bit)."""
    n = ti.static(N_KINEMATICS_SCALARS)
    return PairKinematics(*([kstate[p, w, i, j] for j in ti.static(range(n))]
                            + [ti.Vector([kstate[p, w, i, n + 3 * j + d] for d in ti.static(range(3))])
                               for j in ti.static(range(len(KINEMATICS_VECTORS)))]))


@ti.func
def read_parameters(params: ti.template(), p, pair):
    """The N_PARAMETERS kinematic parameters of particle p, wing pair `pair` (parameters.py order),
    for runs whose pairs all have the 14-parameter form."""
    return ti.Vector([params[p, pair * N_PARAMETERS + j] for j in ti.static(range(N_PARAMETERS))])


@ti.func
def read_pair_parameters(params: ti.template(), layouts: ti.template(), p, pair):
    """One pair's parameter vector from its column: the 14 parameters, or for a Fourier series its
    frequency and stroke-plane angle (slots I_FREQUENCY, I_STROKE_PLANE, the rest 0); and where its
    series sit (SeriesLayout, used by the Fourier form only)."""
    col = layouts[pair, L_COLUMN]
    values = ti.Vector([0.0] * N_PARAMETERS)
    if layouts[pair, L_FORM] == ti.static(FORM_FOURIER):
        values[I_FREQUENCY] = params[p, col + I_FREQUENCY]
        values[I_STROKE_PLANE] = params[p, col + I_STROKE_PLANE]
    else:
        values = ti.Vector([params[p, col + j] for j in ti.static(range(N_PARAMETERS))])
    n_phi, n_theta = layouts[pair, L_NPHI], layouts[pair, L_NTHETA]
    c_phi = col + 2
    series = SeriesLayout(p=p, weaving_column=c_phi, flapping_column=c_phi + 1 + 2 * n_phi,
                          pitching_column=c_phi + 2 + 2 * (n_phi + n_theta), weaving_harmonics=n_phi,
                          flapping_harmonics=n_theta, pitching_harmonics=layouts[pair, L_NETA])
    return values, series


# ---------------------------------------------------------------- kinematics (3.1.2)
@ti.func
def weaving_angle(t, f, amp, offset, phase, K):
    # Eq. 3-4
    return weaving_angle_scaled(t, f, amp / ti.asin(K), offset, phase, K)


@ti.func
def weaving_angle_scaled(t, f, scale, offset, phase, K):
    """Eq. 3-4 with its scale amp / asin(K) computed once per pair (the same operations in the same order)."""
    return scale * ti.asin(K * ti.sin(2.0 * PI * f * t + phase)) + offset


@ti.func
def flapping_angle(t, f, amp, offset, phase, N):
    # Eq. 3-5 (theta; body printed under Eq. 3-6, NOTES 1)
    return amp * ti.cos(2.0 * PI * N * f * t + phase) + offset


@ti.func
def pitching_angle(t, f, amp, offset, phase, C_eta, sign):
    # Eq. 3-6 (eta; body printed under Eq. 3-5, NOTES 1); sign = pitch_phase_sign
    return pitching_angle_scaled(t, f, amp / ti.tanh(C_eta), offset, phase, C_eta, sign)


@ti.func
def pitching_angle_scaled(t, f, scale, offset, phase, C_eta, sign):
    """Eq. 3-6 with its scale amp / tanh(C_eta) computed once per pair (the same operations in the same order)."""
    return scale * ti.tanh(C_eta * ti.sin(2.0 * PI * f * t + sign * phase)) + offset


@ti.func
def weaving_rates(t, f, amp, phase, K):
    """Exact dphi/dt and d2phi/dt2 of Eq. 3-4."""
    w0 = 2.0 * PI * f
    chi = w0 * t + phase
    A = amp / ti.asin(K)
    q = 1.0 - K * K * ti.sin(chi) ** 2
    return A * K * w0 * ti.cos(chi) / ti.sqrt(q), A * K * w0 * w0 * (K * K - 1.0) * ti.sin(chi) / (q * ti.sqrt(q))


@ti.func
def flapping_rates(t, f, amp, phase, N):
    """Exact dtheta/dt and d2theta/dt2 of Eq. 3-5."""
    w = 2.0 * PI * N * f
    x = w * t + phase
    return -amp * w * ti.sin(x), -amp * w * w * ti.cos(x)


@ti.func
def pitching_rates(t, f, amp, phase, C_eta, sign):
    """Exact deta/dt and d2eta/dt2 of Eq. 3-6."""
    w0 = 2.0 * PI * f
    chi = w0 * t + sign * phase
    B = amp / ti.tanh(C_eta)
    z = C_eta * ti.sin(chi)
    sech2 = 1.0 - ti.tanh(z) ** 2
    rate = B * C_eta * w0 * ti.cos(chi) * sech2
    accel = B * C_eta * w0 * w0 * (-ti.sin(chi) * sech2 - 2.0 * C_eta * ti.cos(chi) ** 2 * sech2 * ti.tanh(z))
    return rate, accel


@ti.func
def series_angle(params: ti.template(), p, column, n_harmonics, t, f):
    """x, dx/dt, d2x/dt2 of x0 + sum_k a_k cos(2 pi k f t) + b_k sin(2 pi k f t), the coefficients
    [x0, a1, b1, ...] at params[p, column...] (Fourier form, docs/MODEL.md section 3)."""
    x = params[p, column]
    dx = 0.0
    ddx = 0.0
    for k in range(1, n_harmonics + 1):
        w = 2.0 * PI * k * f
        c, s = ti.cos(w * t), ti.sin(w * t)
        a, b = params[p, column + 2 * k - 1], params[p, column + 2 * k]
        x += a * c + b * s
        dx += w * (b * c - a * s)
        ddx -= w * w * (a * c + b * s)
    return x, dx, ddx


@ti.func
def series_angles(params: ti.template(), series, t, f):
    """phi, theta, eta and their first and second derivatives at t from the Fourier series."""
    p = series.p
    phi, dphi, ddphi = series_angle(params, p, series.weaving_column, series.weaving_harmonics, t, f)
    theta, dtheta, ddtheta = series_angle(params, p, series.flapping_column, series.flapping_harmonics, t, f)
    eta, deta, ddeta = series_angle(params, p, series.pitching_column, series.pitching_harmonics, t, f)
    return phi, dphi, ddphi, theta, dtheta, ddtheta, eta, deta, ddeta


# ---------------------------------------------------------------- frames (3.1.3)
@ti.func
def rotation_beta(b):
    c, s = ti.cos(b), ti.sin(b)
    return ti.Matrix([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


@ti.func
def rotation_theta(th):
    c, s = ti.cos(th), ti.sin(th)
    return ti.Matrix([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


@ti.func
def rotation_phi(ph):
    c, s = ti.cos(ph), ti.sin(ph)
    return ti.Matrix([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


@ti.func
def stroke_to_wing(phi, theta, frame_order):
    """T of docs/MODEL.md section 4: eq_3_21 -> R_theta(-theta) R_phi, printed -> R_phi R_theta."""
    T = rotation_theta(-theta) @ rotation_phi(phi)
    if frame_order == ti.static(FRAME_ORDER_PRINTED):
        T = rotation_phi(phi) @ rotation_theta(theta)
    return T


@ti.func
def earth_to_wing(phi, theta, beta, frame_order):
    """Q = T R_beta: earth -> wing (phi) frame (docs/MODEL.md section 4)."""
    return stroke_to_wing(phi, theta, frame_order) @ rotation_beta(beta)


@ti.func
def span_direction(phi, theta, beta, frame_order):
    """Unit span vector e_hat in the earth frame: first row of Q = T R_beta."""
    Q = stroke_to_wing(phi, theta, frame_order) @ rotation_beta(beta)
    return ti.Vector([Q[0, 0], Q[0, 1], Q[0, 2]])


@ti.func
def wing_angular_velocity(phi, theta, dphi, dtheta, frame_order):
    """omega in the stroke-plane frame (skew(omega) = T_dot^T T)."""
    w = ti.Vector([dtheta * ti.sin(phi), -dtheta * ti.cos(phi), dphi])
    if frame_order == ti.static(FRAME_ORDER_PRINTED):
        w = ti.Vector([dphi * ti.sin(theta), dtheta, dphi * ti.cos(theta)])
    return w


@ti.func
def wing_angular_acceleration(phi, theta, dphi, dtheta, ddphi, ddtheta, frame_order):
    w = ti.Vector([ddtheta * ti.sin(phi) + dtheta * dphi * ti.cos(phi),
                   -ddtheta * ti.cos(phi) + dtheta * dphi * ti.sin(phi), ddphi])
    if frame_order == ti.static(FRAME_ORDER_PRINTED):
        w = ti.Vector([ddphi * ti.sin(theta) + dphi * dtheta * ti.cos(theta), ddtheta,
                       ddphi * ti.cos(theta) - dphi * dtheta * ti.sin(theta)])
    return w


@ti.func
def wrap_half_pi(x):
    """Map an angle into [-pi/2, pi/2) (alpha is defined modulo pi)."""
    return x - PI * ti.floor(x / PI + 0.5)


@ti.func
def angle_of_attack(flow, mode):
    # Eq. 3-28: velocity reading (default) or printed alpha = eta - psi
    alpha = wrap_half_pi(ti.atan2(flow.v, flow.u))
    if mode == ti.static(ANGLE_OF_ATTACK_PRINTED):
        alpha = wrap_half_pi(flow.eta - ti.atan2(flow.w_z, flow.w_y))
    return alpha


@ti.func
def attack_terms(flow, mode):
    """sin 2alpha, cos^2 alpha, sin^2 alpha of the BladeFlow `flow`. For the velocity reading they
    follow from (u, v) without trigonometry (alpha = atan(v/u)); the printed reading needs alpha."""
    u, v = flow.u, flow.v
    q = u * u + v * v
    sin2, cos_sq, sin_sq = 0.0, 1.0, 0.0
    if mode == ti.static(ANGLE_OF_ATTACK_PRINTED):
        alpha = angle_of_attack(flow, mode)
        sin2, cos_sq, sin_sq = ti.sin(2.0 * alpha), ti.cos(alpha) ** 2, ti.sin(alpha) ** 2
    elif q > 0.0:
        sin2, cos_sq, sin_sq = 2.0 * u * v / q, u * u / q, v * v / q
    return sin2, cos_sq, sin_sq


# the rows of a coefficient table (coefficients: table): alpha in degrees, C_L, C_D; set by the engine
coefficient_table = ti.field(REAL, shape=(COEFFICIENT_TABLE_MAX_ROWS, 3))
coefficient_table_rows = ti.field(ti.i32, shape=())


@ti.func
def force_coefficients(flow, sin2, cos_sq, sin_sq, wing, readings):
    """Steady C_L, C_D of the `coefficients` model (docs/MODEL.md section 8) for the BladeFlow `flow`
    with its sin 2alpha, cos^2 alpha, sin^2 alpha; C_L odd and C_D even in alpha. The fits and the
    table need |alpha| itself (one atan2); the thesis and sinusoidal forms do not."""
    model = readings.coefficients
    C_L = wing.translational_coefficient * sin2  # Eq. 3-33 (the induction applies its sign -s)
    C_D = wing.drag_coefficient_0 * cos_sq + wing.drag_coefficient_90 * sin_sq  # Eq. 3-34
    if model == ti.static(COEFFICIENTS_SINUSOIDAL):  # the peer's forms
        C_L = SINUSOIDAL_LIFT * sin2
        C_D = SINUSOIDAL_DRAG[0] + SINUSOIDAL_DRAG[1] * sin_sq
    elif model == ti.static(COEFFICIENTS_ROBOFLY_DEINDUCED):  # Eq. M-9 (docs/MODEL.md section 8b), from the terms
        # A sin a |cos a| (sin^2 a + sin^2 s)^(-1/4), sin a |cos a| = sin 2a / 2 for alpha in [-pi/2, pi/2)
        C_L = 0.5 * ROBOFLY_DEINDUCED_LIFT * sin2 / ti.sqrt(ti.sqrt(sin_sq + ROBOFLY_DEINDUCED_SMOOTHING_SQ))
        C_D = (ROBOFLY_DEINDUCED_DRAG[0] + ROBOFLY_DEINDUCED_DRAG_COS * (cos_sq - sin_sq)
               - ROBOFLY_DEINDUCED_DRAG_SIN * ti.abs(sin2))  # d0 + d1 cos(2|a| + d3)
    elif model == ti.static(COEFFICIENTS_DICKINSON_1999) or model == ti.static(COEFFICIENTS_TABLE):
        alpha = angle_of_attack(flow, readings.angle_of_attack)
        sign = 0.0
        if alpha > 0.0:
            sign = 1.0
        elif alpha < 0.0:
            sign = -1.0
        alpha_deg = ti.abs(alpha) * (180.0 / PI)
        lift, drag = 0.0, 0.0
        if model == ti.static(COEFFICIENTS_DICKINSON_1999):  # Dickinson, Lehmann & Sane 1999, alpha in degrees
            lift = DICKINSON_1999_LIFT[0] + DICKINSON_1999_LIFT[1] * ti.sin(
                (DICKINSON_1999_LIFT[2] * alpha_deg + DICKINSON_1999_LIFT[3]) * (PI / 180.0))
            drag = DICKINSON_1999_DRAG[0] + DICKINSON_1999_DRAG[1] * ti.cos(
                (DICKINSON_1999_DRAG[2] * alpha_deg + DICKINSON_1999_DRAG[3]) * (PI / 180.0))
        else:
            lift, drag = table_coefficients(alpha_deg)
        C_L = sign * lift
        C_D = drag
    return C_L, C_D


@ti.func
def table_coefficients(alpha_deg):
    """C_L, C_D linear between the rows of `coefficient_table` (alpha ascending from 0 to 90)."""
    j = 0
    for m in range(1, coefficient_table_rows[None] - 1):
        if alpha_deg < coefficient_table[m, 0]:
            break
        j = m
    t = (alpha_deg - coefficient_table[j, 0]) / (coefficient_table[j + 1, 0] - coefficient_table[j, 0])
    lift = coefficient_table[j, 1] + t * (coefficient_table[j + 1, 1] - coefficient_table[j, 1])
    drag = coefficient_table[j, 2] + t * (coefficient_table[j + 1, 2] - coefficient_table[j, 2])
    return lift, drag


@ti.func
def tip_loss(r_hat, sin_psi, cos_psi, n_wing):
    # Eqs. 3-37, 3-38 with |sin psi_t|; psi_t = atan(r_hat tan psi) written algebraically
    # 1 / |sin psi_t| = sqrt(cos^2 psi + r_hat^2 sin^2 psi) / (r_hat |sin psi|)
    x = 0.5 * n_wing * (1.0 - r_hat) * ti.sqrt(cos_psi * cos_psi + r_hat * r_hat * sin_psi * sin_psi) / (
        r_hat * ti.abs(sin_psi))
    F_m = 1.0  # for x > 40, exp(-x) < 5e-18 and F_m rounds to 1 (saves exp and acos)
    if x < 40.0:
        y = ti.exp(-x)
        if y < 0.02:  # acos y = pi/2 - asin y, Taylor series; next term 35/1152 y^9 < 2e-17 (saves acos)
            y2 = y * y
            F_m = 1.0 - 2.0 / PI * y * (1.0 + y2 * (1.0 / 6.0 + y2 * (3.0 / 40.0 + y2 * (5.0 / 112.0))))
        else:
            F_m = 2.0 / PI * ti.acos(y)
    return F_m


# ---------------------------------------------------------------- induced flow (3.2.1, 3.2.3)
@ti.func
def induction_update(a, ap, v_y, v_z, s, r_hat, sigma, kin, wing, flight, induction, readings):
    """One sweep of steps 1-8 of 3.2.3 for one element (flow v_y, v_z, sign s of v_y, r/R, solidity
    sigma; pitch from `kin`): new (limited) a, a' and the limited/degenerate flags.

    Written with as few divisions as the formulas allow: |w| = |(u, v)| (R_eta is a rotation), so
    psi and alpha follow from one reciprocal; Eqs. 3-39..3-41 are combined into one division each."""
    c_eta, s_eta = kin.cos_eta, kin.sin_eta
    alpha_mode = readings.angle_of_attack
    w_y = v_y * (1.0 - ap)  # Eq. 3-29
    w_z = v_z * (1.0 + a)
    h2 = w_y * w_y + w_z * w_z
    inv_h = 0.0
    if h2 > 0.0:
        inv_h = 1.0 / ti.sqrt(h2)
    sin_psi, cos_psi = w_z * inv_h, ti.abs(w_y) * inv_h  # psi = atan2(w_z, |w_y|)
    if h2 == 0.0:
        cos_psi = 1.0
    u = c_eta * w_y - s_eta * w_z
    v = s_eta * w_y + c_eta * w_z
    flow = BladeFlow(u=u, v=v, w_y=w_y, w_z=w_z, eta=kin.eta)
    sin2, cos_sq, sin_sq = 0.0, 1.0, 0.0
    if alpha_mode == ti.static(ANGLE_OF_ATTACK_PRINTED):
        sin2, cos_sq, sin_sq = attack_terms(flow, alpha_mode)
    elif h2 > 0.0:  # alpha = atan(v / u), u^2 + v^2 = h^2
        inv_h2 = inv_h * inv_h
        sin2, cos_sq, sin_sq = 2.0 * u * v * inv_h2, u * u * inv_h2, v * v * inv_h2
    C_L, C_D = force_coefficients(flow, sin2, cos_sq, sin_sq, wing, readings)  # Eqs. 3-33, 3-34 or the model
    C_L = -s * C_L  # sign -s of Eq. 3-33 (3.2.3 step 4)
    C_y = C_L * sin_psi + C_D * cos_psi  # Eq. 3-32
    C_z = C_L * cos_psi - C_D * sin_psi
    a_new = 0.0
    ap_new = 0.0
    limited = 0
    degenerate = 0
    if ti.abs(sin_psi) < 1e-12 or ti.abs(cos_psi) < 1e-12:
        degenerate = 1  # no through-flow: momentum relations are 0/0
    else:
        F_m = 1.0
        if readings.tip_loss == ti.static(ON):
            F_m = tip_loss(r_hat, sin_psi, cos_psi, flight.wings_per_pair)
        # Eqs. 3-39..3-41: a = sigma K_a / (F - sigma K_a), K_a = C_z / (4 sin^2 psi)
        den = 4.0 * sin_psi * sin_psi * F_m - sigma * C_z
        a_raw = ti.math.inf
        if den > 0.0:
            a_raw = sigma * C_z / den
        # a' = sigma K_a' / (F + sigma K_a'), K_a' = C_y / (4 cos psi sin psi); cos psi > 0 here
        den_p = 4.0 * cos_psi * sin_psi * F_m + sigma * C_y
        ap_raw = ti.math.inf
        if den_p * sin_psi > 0.0:
            ap_raw = sigma * C_y / den_p
        a_new = ti.min(ti.max(a_raw, 0.0), induction.limit)  # limiter, step 7 of 3.2.3
        ap_new = ti.min(ti.max(ap_raw, 0.0), induction.limit)
        if a_new != a_raw or ap_new != ap_raw:
            limited = 1
    return a_new, ap_new, limited, degenerate


@ti.func
def lanes(x):
    """A LANES-vector with x in every lane (int or float, as x is)."""
    return ti.Vector([x] * LANES)


@ti.func
def solve_induction(flow, kin, wing, flight, induction, readings):
    """Fixed-point iteration of 3.2.3 for LANES element-steps at once (one per lane of the
    ElementLanes `flow`); returns InductionLanes.

    Each lane follows exactly the scalar iteration (its own stopping test, its own shortcut); the
    lanes only share the loop, so that the CPU overlaps their dependency chains (one sweep of one
    element is a chain of sqrt, divisions, exp and acos, each waiting on the last). A lane that has
    stopped is skipped. Per lane: a, a', iterations (as the thesis's loop counts them), converged,
    limited, degenerate and the sweeps actually computed (fewer than iterations after a 2-cycle
    shortcut).

    Exact shortcut: the update depends on (a, a') only, so once a state repeats bit for bit after
    two sweeps the iteration is a 2-cycle (the limiter ping-pong of NOTES) and the state after
    `max_iterations` sweeps is known from the parity; the result is identical to iterating on."""
    max_iterations = induction.max_iterations
    tol, floor = induction.tolerance, induction.tolerance_floor
    s = lanes(1.0)
    a = lanes(induction.initial)
    ap = lanes(induction.initial)
    a_old = lanes(-1.0)  # state one sweep before (a, ap)
    ap_old = lanes(-1.0)
    lim_last = lanes(0)
    iterations = lanes(0)
    converged = lanes(0)
    limited = lanes(0)
    degenerate = lanes(0)
    sweeps = lanes(0)
    active = lanes(0)
    for l in ti.static(range(LANES)):
        if flow.v_y[l] < 0.0:
            s[l] = -1.0
        if flow.valid[l] == 1:
            active[l] = 1
    for j in range(max_iterations):
        n_active = 0
        for l in ti.static(range(LANES)):
            if active[l] == 1:
                iterations[l] = j + 1
                sweeps[l] = j + 1
                a_new, ap_new, lim, is_degenerate = induction_update(
                    a[l], ap[l], flow.v_y[l], flow.v_z[l], s[l], flow.r_hat[l], flow.sigma[l], kin, wing, flight,
                    induction, readings)
                degenerate[l] = is_degenerate
                limited[l] = lim
                if is_degenerate == 1 or (ti.abs(a_new - a[l]) <= tol * ti.max(ti.abs(a[l]), floor)
                                          and ti.abs(ap_new - ap[l]) <= tol * ti.max(ti.abs(ap[l]), floor)):
                    converged[l] = 1
                    a[l], ap[l] = a_new, ap_new
                    active[l] = 0
                elif a_new == a_old[l] and ap_new == ap_old[l]:  # 2-cycle: fast-forward to max_iterations
                    if (max_iterations - (j + 1)) % 2 == 1:
                        a_new, ap_new = a[l], ap[l]
                        limited[l] = lim_last[l]
                    a[l], ap[l] = a_new, ap_new
                    iterations[l] = max_iterations
                    active[l] = 0
                else:
                    a_old[l], ap_old[l] = a[l], ap[l]
                    a[l], ap[l] = a_new, ap_new
                    lim_last[l] = lim
                    n_active += 1
        if n_active == 0:
            break
    return InductionLanes(a=a, a_prime=ap, iterations=iterations, converged=converged, limited=limited,
                          degenerate=degenerate, sweeps=sweeps)


@ti.func
def stencil(i, n_time):
    """The steps a, b, c of the finite differences at step i (Eqs. 3-9..3-11): i-1, i, i+1, and at
    the ends of the grid the three first or last steps."""
    ia, ib, ic = i - 1, i, i + 1
    if i == 0:
        ia, ib, ic = 0, 1, 2
    elif i == n_time - 1:
        ia, ib, ic = n_time - 3, n_time - 2, n_time - 1
    return ia, ib, ic


@ti.func
def span_derivatives(phi, theta, dphi, dtheta, ddphi, ddtheta, beta, frame):
    """Exact d e_hat/dt and d2 e_hat/dt2 (earth frame) from the angles and their exact rates:
    omega x e and omega_dot x e + omega x (omega x e) in the stroke plane, rotated by R_beta^T."""
    T0 = stroke_to_wing(phi, theta, frame)
    e_sp = ti.Vector([T0[0, 0], T0[0, 1], T0[0, 2]])
    om = wing_angular_velocity(phi, theta, dphi, dtheta, frame)
    om_dot = wing_angular_acceleration(phi, theta, dphi, dtheta, ddphi, ddtheta, frame)
    Rb_T = rotation_beta(beta).transpose()
    de = Rb_T @ om.cross(e_sp)
    dde = Rb_T @ (om_dot.cross(e_sp) + om.cross(om.cross(e_sp)))
    return de, dde


@ti.func
def step_kinematics(parameters, i, n_time, readings):
    """Angles, rates and span-vector derivatives at time step i (Eqs. 3-4..3-11): a PairKinematics
    with the earth-frame fields filled (pair_kinematics adds the wing-frame ones).

    parameters: the N_PARAMETERS kinematic parameters of one pair of one particle. Finite
    differences (the default) recompute the angles at the stencil points; otherwise the exact
    derivatives are used."""
    frame = readings.frame_order
    pitch_sign = readings.pitch_sign()
    f = parameters[I_FREQUENCY]
    beta = parameters[I_STROKE_PLANE]
    phi_m = parameters[I_WEAVING_AMPLITUDE]
    theta_m = parameters[I_FLAPPING_AMPLITUDE]
    eta_m = parameters[I_PITCHING_AMPLITUDE]
    phi_0 = parameters[I_WEAVING_OFFSET]
    theta_0 = parameters[I_FLAPPING_OFFSET]
    eta_0 = parameters[I_PITCHING_OFFSET]
    ph_phi = parameters[I_WEAVING_PHASE]
    ph_theta = parameters[I_FLAPPING_PHASE]
    ph_eta = parameters[I_PITCHING_PHASE]
    K = parameters[I_WEAVING_SHAPE_K]
    N = parameters[I_FLAPPING_MULTIPLIER_N]
    C_eta = parameters[I_PITCHING_SHAPE_C_ETA]
    dt = 1.0 / (f * (n_time - 1))
    t = i * dt
    ia, ib, ic = stencil(i, n_time)
    ta, tb, tc = ia * dt, ib * dt, ic * dt
    phi_scale = phi_m / ti.asin(K)  # once per pair and step, not per stencil point (Eqs. 3-4, 3-6)
    eta_scale = eta_m / ti.tanh(C_eta)
    phi = weaving_angle_scaled(t, f, phi_scale, phi_0, ph_phi, K)
    theta = flapping_angle(t, f, theta_m, theta_0, ph_theta, N)
    eta = pitching_angle_scaled(t, f, eta_scale, eta_0, ph_eta, C_eta, pitch_sign)
    e_hat = span_direction(phi, theta, beta, frame)
    dphi, dtheta, deta, ddeta = 0.0, 0.0, 0.0, 0.0
    de = ti.Vector([0.0, 0.0, 0.0])
    dde = ti.Vector([0.0, 0.0, 0.0])
    if readings.derivatives == ti.static(DERIVATIVES_FINITE_DIFFERENCE):
        phi_a = weaving_angle_scaled(ta, f, phi_scale, phi_0, ph_phi, K)
        phi_c = weaving_angle_scaled(tc, f, phi_scale, phi_0, ph_phi, K)
        th_a = flapping_angle(ta, f, theta_m, theta_0, ph_theta, N)
        th_c = flapping_angle(tc, f, theta_m, theta_0, ph_theta, N)
        et_a = pitching_angle_scaled(ta, f, eta_scale, eta_0, ph_eta, C_eta, pitch_sign)
        et_c = pitching_angle_scaled(tc, f, eta_scale, eta_0, ph_eta, C_eta, pitch_sign)
        e_a = span_direction(phi_a, th_a, beta, frame)
        e_c = span_direction(phi_c, th_c, beta, frame)
        phi_b, th_b, et_b, e_b = phi, theta, eta, e_hat  # ib = i between the ends: the step's own angles
        if ib != i:  # the ends (Eqs. 3-9, 3-11): the middle point of the three first or last steps
            phi_b = weaving_angle_scaled(tb, f, phi_scale, phi_0, ph_phi, K)
            th_b = flapping_angle(tb, f, theta_m, theta_0, ph_theta, N)
            et_b = pitching_angle_scaled(tb, f, eta_scale, eta_0, ph_eta, C_eta, pitch_sign)
            e_b = span_direction(phi_b, th_b, beta, frame)
        if i == 0:  # Eq. 3-9
            dphi, dtheta, deta = (phi_b - phi_a) / dt, (th_b - th_a) / dt, (et_b - et_a) / dt
            de = (e_b - e_a) / dt
        elif i == n_time - 1:  # Eq. 3-11
            dphi, dtheta, deta = (phi_c - phi_b) / dt, (th_c - th_b) / dt, (et_c - et_b) / dt
            de = (e_c - e_b) / dt
        else:  # Eq. 3-10
            dphi, dtheta, deta = ((phi_c - phi_a) / (2.0 * dt), (th_c - th_a) / (2.0 * dt),
                                  (et_c - et_a) / (2.0 * dt))
            de = (e_c - e_a) / (2.0 * dt)
        ddeta = (et_a - 2.0 * et_b + et_c) / (dt * dt)
        dde = (e_a - 2.0 * e_b + e_c) / (dt * dt)
    else:
        dphi, ddphi = weaving_rates(t, f, phi_m, ph_phi, K)
        dtheta, ddtheta = flapping_rates(t, f, theta_m, ph_theta, N)
        deta, ddeta = pitching_rates(t, f, eta_m, ph_eta, C_eta, pitch_sign)
        de, dde = span_derivatives(phi, theta, dphi, dtheta, ddphi, ddtheta, beta, frame)
    return PairKinematics(frequency=f, beta=beta, phi=phi, theta=theta, eta=eta, dphi=dphi, dtheta=dtheta, deta=deta,
                          ddeta=ddeta, e_hat=e_hat, span_velocity=de, span_acceleration=dde)


@ti.func
def series_kinematics(kinematic_parameters, params: ti.template(), series, i, n_time, readings):
    """step_kinematics for a pair whose angles are Fourier series (forms fourier and time_series):
    the same time grid, stencils (Eqs. 3-9..3-11) and frames; the exact rates of the series."""
    frame = readings.frame_order
    f = kinematic_parameters[I_FREQUENCY]
    beta = kinematic_parameters[I_STROKE_PLANE]
    dt = 1.0 / (f * (n_time - 1))
    t = i * dt
    phi, dphi, ddphi, theta, dtheta, ddtheta, eta, deta, ddeta = series_angles(params, series, t, f)
    e_hat = span_direction(phi, theta, beta, frame)
    de = ti.Vector([0.0, 0.0, 0.0])
    dde = ti.Vector([0.0, 0.0, 0.0])
    if readings.derivatives == ti.static(DERIVATIVES_FINITE_DIFFERENCE):
        ia, ib, ic = stencil(i, n_time)
        phi_a, _, _, th_a, _, _, et_a, _, _ = series_angles(params, series, ia * dt, f)
        phi_b, _, _, th_b, _, _, et_b, _, _ = series_angles(params, series, ib * dt, f)
        phi_c, _, _, th_c, _, _, et_c, _, _ = series_angles(params, series, ic * dt, f)
        e_a = span_direction(phi_a, th_a, beta, frame)
        e_b = span_direction(phi_b, th_b, beta, frame)
        e_c = span_direction(phi_c, th_c, beta, frame)
        h = 2.0 * dt  # Eq. 3-10
        lo, hi_phi, hi_th, hi_et, e_lo, e_hi = phi_a, phi_c, th_c, et_c, e_a, e_c
        th_lo, et_lo = th_a, et_a
        if i == 0:  # Eq. 3-9
            h, hi_phi, hi_th, hi_et, e_hi = dt, phi_b, th_b, et_b, e_b
        elif i == n_time - 1:  # Eq. 3-11
            h, lo, th_lo, et_lo, e_lo = dt, phi_b, th_b, et_b, e_b
        dphi, dtheta, deta = (hi_phi - lo) / h, (hi_th - th_lo) / h, (hi_et - et_lo) / h
        de = (e_hi - e_lo) / h
        ddeta = (et_a - 2.0 * et_b + et_c) / (dt * dt)
        dde = (e_a - 2.0 * e_b + e_c) / (dt * dt)
    else:
        de, dde = span_derivatives(phi, theta, dphi, dtheta, ddphi, ddtheta, beta, frame)
    return PairKinematics(frequency=f, beta=beta, phi=phi, theta=theta, eta=eta, dphi=dphi, dtheta=dtheta, deta=deta,
                          ddeta=ddeta, e_hat=e_hat, span_velocity=de, span_acceleration=dde)


@ti.func
def form_kinematics(form, kinematic_parameters, params: ti.template(), series, i, n_time, readings):
    """The pair's step kinematics in its form (the code, a run-time value): Eqs. 3-4..3-6 or a
    Fourier series."""
    kin = PairKinematics()
    if form == ti.static(FORM_FOURIER):
        kin = series_kinematics(kinematic_parameters, params, series, i, n_time, readings)
    else:
        kin = step_kinematics(kinematic_parameters, i, n_time, readings)
    return kin


# ---------------------------------------------------------------- one pair, one time step
@ti.func
def flight_path_velocity(readings, flight):
    """V d̂_p, the insect's velocity in the earth frame (Eq. 3-12 along a climbing path, docs/MODEL.md
    section 15): V cos(gamma) along the flight direction (+-y), V sin(gamma) up (z)."""
    return ti.Vector([0.0, readings.direction_sign() * flight.horizontal_speed, flight.vertical_speed])


@ti.func
def pair_kinematics(kinematic_parameters, i, n_time, readings, flight, form, params: ti.template(), series):
    """Everything the element loop and the step results need of one pair at step i, computed once:
    step_kinematics (or series_kinematics), plus the flapping velocity and acceleration per unit
    radius and the flight velocity in the wing frame (Eq. 3-12) and cos/sin of the pitch."""
    kin = form_kinematics(form, kinematic_parameters, params, series, i, n_time, readings)
    Q = earth_to_wing(kin.phi, kin.theta, kin.beta, readings.frame_order)  # earth -> wing (phi)
    kin.flap_velocity = Q @ kin.span_velocity
    kin.flap_acceleration = Q @ kin.span_acceleration
    kin.flight_velocity = Q @ flight_path_velocity(readings, flight)
    kin.cos_eta, kin.sin_eta = ti.cos(kin.eta), ti.sin(kin.eta)
    return kin


@ti.func
def element_lanes(r: ti.template(), chord: ti.template(), pair, k0, n_span, vz_factor, kin, wing, flight, for_induction):
    """Flow of the LANES span elements k0, k0+1, ... of one pair (wing frame, Eq. 3-12): v_y, v_z
    (v_z x vz_factor, Eq. 3-44), r_hat, solidity sigma (Eq. 3-42) and which lanes hold an element.
    r_hat and sigma (two divisions per element) only where for_induction (the thesis's iteration
    reads them; 0.5 and 0 otherwise)."""
    v_y = lanes(0.0)
    v_z = lanes(0.0)
    r_hat = lanes(0.5)
    sigma = lanes(0.0)
    valid = lanes(0)
    for l in ti.static(range(LANES)):
        k = k0 + l
        if k < n_span:
            rk = r[pair, k]
            Vw = rk * kin.flap_velocity + kin.flight_velocity
            v_y[l] = Vw[1]
            v_z[l] = Vw[2] * vz_factor[l]  # Eq. 3-44: the hindwing sees v_z (1 + a_f)
            if for_induction:
                r_hat[l] = rk / wing.span
                sigma[l] = flight.wings_per_pair * chord[pair, k] / (2.0 * PI * rk)  # Eq. 3-42
            valid[l] = 1
    return ElementLanes(v_y=v_y, v_z=v_z, r_hat=r_hat, sigma=sigma, valid=valid)


@ti.func
def added_masses(c, wing, flight):
    """m11, m22 of Eq. 3-18 for an element of chord c."""
    rho, b_t = flight.air_density, wing.thickness
    return 0.25 * PI * rho * b_t * b_t, 0.25 * PI * rho * c * c


@ti.func
def aero_blade_force(flow, speed, C_L, C_D, c, deta, a_u, a_v, wing, flight):
    """Aerodynamic force per unit span in the blade frame (F_y, F_z) of an element of chord c in the
    BladeFlow `flow` (|w| = speed, blade-frame acceleration a_u, a_v): circulation (Eqs. 3-13,
    3-17), added mass (Eq. 3-14) and viscous drag (Eqs. 3-16, 3-34), with the steady C_L, C_D of
    `force_coefficients` (the thesis's C_t sin 2alpha and Eq. 3-34, or another coefficient model)."""
    u, v = flow.u, flow.v
    rho, C_r = flight.air_density, wing.rotational_coefficient
    m11, m22 = added_masses(c, wing, flight)
    C_r_reversed = wing.rotational_coefficient_reversed
    lead = ti.min(1.0, ti.max(-1.0, -u / ti.max(speed * ROTATION_EDGE_BAND, 1e-30)))  # +1: leading edge first
    C_rot = 0.5 * (C_r + C_r_reversed) + 0.5 * lead * (C_r - C_r_reversed)  # linear in the axis position
    gamma = -0.5 * C_L * speed * c + 0.5 * C_rot * deta * c * c  # Eq. 3-17 with C_t sin 2alpha -> C_L
    drag = 0.5 * rho * c * C_D * speed
    F_y = -rho * v * gamma + (m22 * v * deta - m11 * a_u) - drag * u  # Eqs. 3-13, 3-14, 3-16
    F_z = rho * u * gamma + (m11 * u * deta - m22 * a_v) - drag * v
    return F_y, F_z


@ti.func
def direct_coefficients(readings):
    """Whether the steady coefficients can be written from (u, v) without alpha (`direct_blade_force`):
    the velocity reading of alpha with the thesis's, the sinusoidal or the robofly_deinduced forms
    (their constants: `direct_constants`)."""
    direct = readings.angle_of_attack != ti.static(ANGLE_OF_ATTACK_PRINTED) and (
        readings.coefficients == ti.static(COEFFICIENTS_THESIS)
        or readings.coefficients == ti.static(COEFFICIENTS_SINUSOIDAL)
        or readings.coefficients == ti.static(COEFFICIENTS_ROBOFLY_DEINDUCED))
    return direct


@ti.func
def direct_blade_force(u, v, c, deta, a_u, a_v, lift, drag_0, drag_90, robofly, wing, flight):
    """aero_blade_force for the coefficients of `direct_coefficients`, from one 1/|w| and no alpha:
    sin 2a |w| = 2uv/|w|, C_D |w| = (drag_0 u^2 + drag_90 v^2)/|w| (Eqs. 3-33, 3-34), or, where
    `robofly` (a run-time flag), Eq. M-9: C_L |w| = A u v (|w|^2 (v^2 + sin^2 s |w|^2))^(-1/4),
    C_D |w| = d0 |w| + (d1 cos d3 (u^2 - v^2) - d1 sin d3 2|uv|)/|w|; the leading-edge blend
    -u/(|w| sin 10 deg). 0 where |w| = 0, as there. The same forces as aero_blade_force with
    force_coefficients to the last digits (one reciprocal instead of the divisions there).
    Returns F_y, F_z (blade frame, per unit span) and |w|."""
    rho = flight.air_density
    C_r, C_rr = wing.rotational_coefficient, wing.rotational_coefficient_reversed
    m11, m22 = added_masses(c, wing, flight)
    q = u * u + v * v
    inv = ti.select(q > 0.0, 1.0 / ti.sqrt(ti.max(q, 1e-300)), 0.0)  # 1/|w|
    lead = ti.min(1.0, ti.max(-1.0, -u * inv * (1.0 / ROTATION_EDGE_BAND)))  # +1: leading edge first
    C_rot = 0.5 * (C_r + C_rr) + 0.5 * lead * (C_r - C_rr)
    lift_w = 0.0  # C_L |w|
    drag_w = 0.0  # C_D |w|
    if robofly:
        qt = q * (v * v + ROBOFLY_DEINDUCED_SMOOTHING_SQ * q)  # |w|^4 (sin^2 a + sin^2 s), sin a = v/|w|
        lift_w = ti.select(qt > 0.0, ROBOFLY_DEINDUCED_LIFT * u * v / ti.sqrt(ti.sqrt(ti.max(qt, 1e-300))), 0.0)
        drag_w = (ROBOFLY_DEINDUCED_DRAG[0] * q * inv + (ROBOFLY_DEINDUCED_DRAG_COS * (u * u - v * v)
                  - ROBOFLY_DEINDUCED_DRAG_SIN * 2.0 * ti.abs(u * v)) * inv)
    else:
        lift_w = 2.0 * lift * u * v * inv
        drag_w = (drag_0 * u * u + drag_90 * v * v) * inv
    gamma = -0.5 * lift_w * c + 0.5 * C_rot * deta * c * c  # Eq. 3-17
    drag = 0.5 * rho * c * drag_w
    F_y = -rho * v * gamma + (m22 * v * deta - m11 * a_u) - drag * u  # Eqs. 3-13, 3-14, 3-16
    F_z = rho * u * gamma + (m11 * u * deta - m22 * a_v) - drag * v
    return F_y, F_z, q * inv


@ti.func
def direct_constants(wing, readings):
    """lift, drag_0, drag_90 of `direct_blade_force` for the coefficients model, and the robofly flag."""
    lift, drag_0, drag_90 = wing.translational_coefficient, wing.drag_coefficient_0, wing.drag_coefficient_90
    if readings.coefficients == ti.static(COEFFICIENTS_SINUSOIDAL):
        lift, drag_0 = SINUSOIDAL_LIFT, SINUSOIDAL_DRAG[0]
        drag_90 = SINUSOIDAL_DRAG[0] + SINUSOIDAL_DRAG[1]
    return lift, drag_0, drag_90, readings.coefficients == ti.static(COEFFICIENTS_ROBOFLY_DEINDUCED)


@ti.func
def element_loads(rk, c, v_y, v_z, a, ap, dw_y, dw_z, kin, wing, flight, readings):
    """Aerodynamic loads of one element-step (radius rk, chord c, flow v_y, v_z) with its induction
    factors a, a' (Eqs. 3-13, 3-14, 3-16..3-18), or with the momentum model's additive induced
    velocity dw_y, dw_z and a = a' = 0 (Eq. M-6).

    Returns the aerodynamic force per element (wing frame, x dr), the added-mass pitching torque
    (m11 - m22) u v dr of Eq. 3-22 (its inertia and viscous terms are station constants times step
    values: `step_inertial_sums`), |w| and the BladeFlow, from which the histories take alpha and
    psi (computed only where they are recorded)."""
    dr = wing.element_width
    c_eta, s_eta, deta = kin.cos_eta, kin.sin_eta, kin.deta
    q_dde = kin.flap_acceleration
    w_y = v_y * (1.0 - ap) + dw_y  # Eq. 3-29 (Eq. M-6)
    w_z = v_z * (1.0 + a) + dw_z
    u = c_eta * w_y - s_eta * w_z  # blade frame, V_eta = R_eta V_phi
    v = s_eta * w_y + c_eta * w_z
    flow = BladeFlow(u=u, v=v, w_y=w_y, w_z=w_z, eta=kin.eta)
    m11, m22 = added_masses(c, wing, flight)  # Eq. 3-18
    acc_y = rk * q_dde[1]
    acc_z = rk * q_dde[2]
    a_u = c_eta * acc_y - s_eta * acc_z
    a_v = s_eta * acc_y + c_eta * acc_z
    F_y, F_z, speed = 0.0, 0.0, 0.0
    if direct_coefficients(readings):  # the default: no alpha, one 1/|w| (direct_blade_force)
        lift, drag_0, drag_90, robofly = direct_constants(wing, readings)
        F_y, F_z, speed = direct_blade_force(u, v, c, deta, a_u, a_v, lift, drag_0, drag_90, robofly, wing, flight)
    else:
        sin2, cos_sq, sin_sq = attack_terms(flow, readings.angle_of_attack)
        speed = ti.sqrt(u * u + v * v)
        C_L, C_D = force_coefficients(flow, sin2, cos_sq, sin_sq, wing, readings)  # Eqs. 3-33, 3-34 or the model
        F_y, F_z = aero_blade_force(flow, speed, C_L, C_D, c, deta, a_u, a_v, wing, flight)
    F_aero = ti.Vector([0.0, c_eta * F_y + s_eta * F_z, -s_eta * F_y + c_eta * F_z]) * dr  # R_eta^T
    torque = (m11 - m22) * u * v * dr  # Eq. 3-22, its added-mass term
    return F_aero, torque, speed, flow


@ti.func
def step_inertial_sums(kin, wing, readings, sums):
    """The span sums `sums` with the terms of each element that are a station constant times a
    step value, summed once per step from the wing constants (mass_moment_1, ...): the inertial
    force -m' r a_flap dr and its moment (d'Alembert, Eq. 3-15; or Eq. 3-15's flapping-only
    velocities with eta_dot), and Eq. 3-22's -I_a eta_ddot - (pi/16) rho c^4 (mu1 f + mu2 |eta_dot|)
    eta_dot, per element the same as the loop's sum to the last digits."""
    q_de, q_dde = kin.flap_velocity, kin.flap_acceleration
    c_eta, s_eta, deta = kin.cos_eta, kin.sin_eta, kin.deta
    F_unit = -q_dde  # per unit of m' r dr, already in the wing frame
    if readings.wing_inertia == ti.static(WING_INERTIA_EQ_3_15):  # Eq. 3-15, flapping-only velocities
        u_f = c_eta * q_de[1] - s_eta * q_de[2]
        v_f = s_eta * q_de[1] + c_eta * q_de[2]
        Fi_y = v_f * deta
        Fi_z = -u_f * deta
        F_unit = ti.Vector([0.0, c_eta * Fi_y + s_eta * Fi_z, -s_eta * Fi_y + c_eta * Fi_z])
    sums.inertial_force = wing.mass_moment_1 * F_unit
    sums.inertial_force_moment = wing.mass_moment_2 * F_unit
    visc_rate = wing.viscous_torque_mu1 * kin.frequency + wing.viscous_torque_mu2 * ti.abs(deta)
    sums.pitching_torque += -wing.pitch_inertia_sum * kin.ddeta - wing.viscous_torque_sum * visc_rate * deta
    return sums


@ti.func
def pair_step_results(kin, sums, wing, flight, readings):
    """Span sums of one pair -> L/W, T/W, power needed (Eqs. 3-20, 3-21, 3-23, 3-24) at one step,
    with the pair's kinematics `kin` of that step (pair_kinematics)."""
    T = stroke_to_wing(kin.phi, kin.theta, readings.frame_order)
    R_beta_t = rotation_beta(kin.beta).transpose()
    T_t = T.transpose()
    Fe_aero = R_beta_t @ (T_t @ sums.aero_force)  # earth frame
    Fe_iner = R_beta_t @ (T_t @ sums.inertial_force)
    e_sp = ti.Vector([T[0, 0], T[0, 1], T[0, 2]])
    M_aero = e_sp.cross(T_t @ sums.aero_force_moment)  # moments about the root, stroke-plane frame (Eq. 3-21)
    M_iner = e_sp.cross(T_t @ sums.inertial_force_moment)
    torque = sums.pitching_torque
    n_wing = flight.wings_per_pair
    weight = flight.weight()
    P_aero = 0.0
    P_iner = 0.0
    if readings.power_pairing == ti.static(POWER_PAIRING_RIGID_BODY):  # exact rigid-body power
        omega_wing = wing_angular_velocity(kin.phi, kin.theta, kin.dphi, kin.dtheta,
                                           readings.frame_order) - kin.deta * e_sp
        P_aero = -n_wing * (M_aero - torque * e_sp).dot(omega_wing)
        P_iner = -n_wing * M_iner.dot(omega_wing)
    else:  # Eqs. 3-23, 3-24 as printed: M_x.Om_eta + M_y.Om_theta + M_z.Om_phi
        rates = ti.Vector([kin.deta, kin.dtheta, kin.dphi])
        M_aero[0] -= torque
        P_aero = -n_wing * M_aero.dot(rates)
        P_iner = -n_wing * M_iner.dot(rates)
    lift = n_wing * (Fe_aero[2] + Fe_iner[2]) / weight  # Eq. 3-20
    thrust = n_wing * readings.direction_sign() * (Fe_aero[1] + Fe_iner[1]) / weight
    return StepResults(lift_to_weight=lift, thrust_to_weight=thrust, power_aero_per_kg=P_aero / flight.body_mass,
                       power_inertial_per_kg=P_iner / flight.body_mass, lift_force_aero=n_wing * Fe_aero[2],
                       drag_force_aero=n_wing * ti.abs(Fe_aero[1]),
                       reference_speed=wing.radius_of_gyration * kin.span_velocity.norm(),
                       side_force_aero=n_wing * Fe_aero[1])


@ti.func
def no_induction():
    """Without induced flow: a = a' = 0, no iterations, counted as converged."""
    return InductionLanes(a=lanes(0.0), a_prime=lanes(0.0), iterations=lanes(0), converged=lanes(1),
                          limited=lanes(0), degenerate=lanes(0), sweeps=lanes(0))


@ti.func
def pair_span_block(stations: ti.template(), recording: ti.template(), record, pair, k0, i, vz_factor, dw_y, dw_z,
                    kin, wing, flight, induction, readings, sums, counts):
    """Span elements k0 .. k0 + LANES - 1 of one pair at step i: induction solve (all lanes
    together), element forces, added to the pair's span sums in increasing k. Returns the sums,
    the InductionCounts and the lanes' axial induction, which the hindwing takes (Eq. 3-44).
    stations: the Stations arrays; recording: the Recording (histories where `record`); dw_y, dw_z:
    the momentum model's induced velocity of the lanes, wing frame (Eq. M-6; zero otherwise)."""
    n_span = stations.r.shape[1]
    thesis_induction = readings.induced_flow == ti.static(INDUCED_FLOW_THESIS)
    flow = element_lanes(stations.r, stations.chord, pair, k0, n_span, vz_factor, kin, wing, flight, thesis_induction)
    ind = no_induction()
    if thesis_induction:
        ind = solve_induction(flow, kin, wing, flight, induction, readings)
    for l in ti.static(range(LANES)):
        k = k0 + l
        if k < n_span:
            rk = stations.r[pair, k]
            Fa, tq, speed, element_flow = element_loads(
                rk, stations.chord[pair, k], flow.v_y[l], flow.v_z[l], ind.a[l],
                ind.a_prime[l], dw_y[l], dw_z[l], kin, wing, flight, readings)
            sums.aero_force += Fa
            sums.aero_force_moment += rk * Fa
            sums.pitching_torque += tq
            if thesis_induction:  # without the iteration every lane adds zeros (no_induction)
                counts = count_element(counts, ind, l)
            if record and k == recording.k75:
                record_element(recording.history, i, pair * HIST_STRIDE, element_flow, readings.angle_of_attack,
                               speed, ind.a[l], ind.a_prime[l])
    return sums, counts, ind.a


@ti.func
def count_element(counts, ind, l: ti.template()):
    """The InductionCounts `counts` with lane l of the InductionLanes `ind` added."""
    return InductionCounts(iterations=counts.iterations + ind.iterations[l],
                           max_iterations=ti.max(counts.max_iterations, ind.iterations[l]),
                           not_converged=counts.not_converged + 1 - ind.converged[l],
                           limited=counts.limited + ind.limited[l], degenerate=counts.degenerate + ind.degenerate[l],
                           sweeps=counts.sweeps + ind.sweeps[l])


@ti.func
def record_element(history: ti.template(), i, offset, flow, alpha_mode, speed, a, ap):
    """The 75 %-span histories of one pair: alpha, |w|, a, a', psi (flow: the BladeFlow)."""
    history[i, offset + H_ALPHA] = angle_of_attack(flow, alpha_mode)
    history[i, offset + H_WREL] = speed
    history[i, offset + H_A] = a
    history[i, offset + H_AP] = ap
    history[i, offset + H_PSI] = ti.atan2(flow.w_z, ti.abs(flow.w_y))


@ti.func
def record_step(steps: ti.template(), history: ti.template(), p, i, pair, results, kin, with_history):
    """Write one pair's per-step results (and, for particle 0, its tip path and angles)."""
    for j in ti.static(range(PAIR_STRIDE)):
        steps[p, i, pair * PAIR_STRIDE + j] = results[PAIR_CHANNELS[j]]
    if with_history == ti.static(ON) and p == 0:
        h = pair * HIST_STRIDE
        angles = ti.Vector([kin.phi, kin.theta, kin.eta])
        for j in ti.static(range(3)):
            history[i, h + H_TIPX + j] = kin.e_hat[j]
            history[i, h + H_PHI + j] = angles[j]


@ti.func
def zero_sums():
    zero = ti.Vector([0.0, 0.0, 0.0])
    return SpanSums(aero_force=zero, aero_force_moment=zero, inertial_force=zero, inertial_force_moment=zero,
                    pitching_torque=0.0)


@ti.func
def trapezoid_weight(i, n_time):
    """Weight of step i in the trapezoidal cycle mean over the n_time steps of one cycle (docs/MODEL.md
    section 11), the mean being the weighted sum / (n_time - 1): 1/2 at the two ends, 1 between."""
    w = 1.0
    if i == 0 or i == n_time - 1:
        w = 0.5
    return w


# ---------------------------------------------------------------- the swarm kernel
@ti.kernel
def evaluate_swarm(params: ti.types.ndarray(), r: ti.types.ndarray(), chord: ti.types.ndarray(),
                   n_time: ti.i32, wing_consts: ti.types.ndarray(),
                   consts: ti.types.ndarray(), opts: ti.types.ndarray(),
                   steps: ti.types.ndarray(), history: ti.types.ndarray(), mstate: ti.types.ndarray(),
                   v_ind: ti.types.ndarray(), wake_factor: ti.f64, layouts: ti.types.ndarray(),
                   kstate: ti.types.ndarray()):
    """One kernel for one or two wing pairs and any kinematics forms: the pair count (the rows of
    `layouts`) and each pair's form (its code in `layouts`) are run-time values like the option
    codes, and the pairs share one copy of the code (run-time loops over the pairs), so that every
    case compiles the same kernel once. layouts: each pair's column, harmonics and form.
    With the momentum model the induced velocity v_ind (P, n_pairs, n_span) solved by
    kernels/momentum.py and the wing-frame directions of mstate (MSTATE_CHANNELS) enter each element
    additively (Eq. M-6; the hindwing also wake_factor x the forewing's, Eq. M-8); otherwise v_ind is
    a placeholder and unused."""
    n_particles = params.shape[0]
    n_span = r.shape[1]
    n_pairs = layouts.shape[0]
    readings = read_readings(opts)
    induction = read_induction(consts, opts)
    with_history = opts[O_HISTORY]
    k75 = opts[O_K75]
    stations = ti.static(Stations(r, chord))
    recording = ti.static(Recording(history, k75))
    for idx in range(n_particles * n_time):  # parallel over (particle x time step)
        p = idx // n_time
        i = idx % n_time
        flight = read_flight(consts)
        fore_wing = read_wing(wing_consts, 0)
        hind_wing = fore_wing
        fore = PairKinematics()
        hind = PairKinematics()
        for w in range(n_pairs):  # each pair's kinematics at step i, as momentum_flow_state computed them
            kin = read_kinematics(kstate, p, w, i)
            if w == 0:
                fore = kin
            else:
                hind = kin
                hind_wing = read_wing(wing_consts, 1)
        # --- span integrals, accumulated in registers (wing frame), per pair; LANES elements at a time,
        # the forewing's block first (the hindwing takes its axial induction, Eq. 3-44)
        fore_sums = zero_sums()
        hind_sums = zero_sums()
        counts = InductionCounts()
        record = with_history == ti.static(ON) and p == 0
        ones = lanes(1.0)
        for kb in range((n_span + LANES - 1) // LANES):
            k0 = kb * LANES
            a_fore = lanes(0.0)
            for w in range(n_pairs):
                kin, wing, sums, vz_factor = fore, fore_wing, fore_sums, ones
                if w == 1:
                    kin, wing, sums = hind, hind_wing, hind_sums
                    if readings.slipstream_coupling == ti.static(ON):
                        vz_factor = ones + a_fore  # forewing's axial induction at the same r/R (Eq. 3-44)
                dw_y, dw_z = lanes(0.0), lanes(0.0)
                if readings.induced_flow == ti.static(INDUCED_FLOW_MOMENTUM):
                    t_y, t_z = mstate[p, w, i, M_TY], mstate[p, w, i, M_TZ]  # t̂ of this pair at step i (Eq. M-6)
                    f_y, f_z = 0.0, 0.0
                    if w == 1:
                        f_y, f_z = mstate[p, w, i, M_FY], mstate[p, w, i, M_FZ]  # the forewing's t̂ (Eq. M-8)
                    for l in ti.static(range(LANES)):
                        k = ti.min(k0 + l, n_span - 1)  # lanes beyond the span are not used
                        v_own = v_ind[p, w, k]
                        if w == 0:
                            dw_y[l] = v_own * t_y  # Eq. M-6
                            dw_z[l] = v_own * t_z
                        else:
                            wake = 0.0
                            if readings.slipstream_coupling == ti.static(ON):
                                wake = wake_factor * v_ind[p, 0, k]  # Eq. M-8
                            dw_y[l] = v_own * t_y + wake * f_y
                            dw_z[l] = v_own * t_z + wake * f_z
                sums, counts, a_block = pair_span_block(stations, recording, record, w, k0, i, vz_factor, dw_y, dw_z,
                                                        kin, wing, flight, induction, readings, sums, counts)
                if w == 0:
                    fore_sums, a_fore = sums, a_block
                else:
                    hind_sums = sums
        # --- per pair: back to the stroke plane and earth; moments and power
        for w in range(n_pairs):
            kin, wing, sums = fore, fore_wing, fore_sums
            if w == 1:
                kin, wing, sums = hind, hind_wing, hind_sums
            sums = step_inertial_sums(kin, wing, readings, sums)
            record_step(steps, history, p, i, w, pair_step_results(kin, sums, wing, flight, readings), kin,
                        with_history)
        for j in ti.static(range(N_COUNTERS)):
            steps[p, i, S_ITER + j] = counts[COUNTERS[j]]


@ti.func
def treated_power(x, negative_power):
    """|P| or max(P, 0) by the negative_power option's code (docs/MODEL.md section 10)."""
    t = ti.abs(x)
    if negative_power == ti.static(NEGATIVE_POWER_POSITIVE_PART):
        t = ti.max(x, 0.0)
    return t


@ti.func
def treated_interval_mean(a, b, negative_power):
    """Mean over one time interval of the treated power of P's linear interpolant from a to b
    (power_quadrature interpolant, docs/MODEL.md section 11): the trapezoid where a and b share a
    sign; across a zero crossing (a b < 0) exactly (|P|: (a^2 + b^2) / (2 (|a| + |b|)); max(P, 0):
    max(a, b)^2 / (2 (|a| + |b|))), continuous with a continuous slope in a and b."""
    m = 0.5 * (treated_power(a, negative_power) + treated_power(b, negative_power))
    if a * b < 0.0:
        s = ti.abs(a) + ti.abs(b)
        top = a * a + b * b
        if negative_power == ti.static(NEGATIVE_POWER_POSITIVE_PART):
            top = ti.max(a, b) * ti.max(a, b)
        m = 0.5 * top / s
    return m


@ti.kernel
def reduce_cycle(steps: ti.types.ndarray(), negative_power: ti.i32, power_quadrature: ti.i32,
                 out: ti.types.ndarray()):
    """Trapezoidal cycle means (docs/MODEL.md section 11), in a fixed order per particle;
    negative_power is the option's code (|P| or its positive part), power_quadrature the code of
    the treated powers' mean (the interpolant's exact mean per interval, or the trapezoid)."""
    n_particles = steps.shape[0]
    n_time = steps.shape[1]
    for p in range(n_particles):
        acc = ti.Vector([0.0] * N_PAIR_CHANNELS)
        n_iter, n_nc, n_lim, n_deg, n_sw = 0.0, 0.0, 0.0, 0.0, 0.0
        max_it = 0.0
        for i in range(n_time):
            w = trapezoid_weight(i, n_time)
            for ch in ti.static(range(N_PAIR_CHANNELS)):
                x = steps[p, i, ch]
                if ti.static(ch % PAIR_STRIDE == P_PAERO or ch % PAIR_STRIDE == P_PINER):
                    if power_quadrature == ti.static(POWER_QUADRATURE_TRAPEZOID):
                        acc[ch] += w * treated_power(x, negative_power)
                    elif i > 0:  # interval i-1 -> i, weight 1 (the n_time - 1 intervals' mean)
                        acc[ch] += treated_interval_mean(steps[p, i - 1, ch], x, negative_power)
                else:
                    acc[ch] += w * x
            n_iter += steps[p, i, S_ITER]
            n_nc += steps[p, i, S_NOTCONV]
            n_lim += steps[p, i, S_LIMITED]
            n_deg += steps[p, i, S_DEGEN]
            n_sw += steps[p, i, S_SWEEPS]
            max_it = ti.max(max_it, steps[p, i, S_MAXIT])
        for ch in ti.static(range(N_PAIR_CHANNELS)):
            out[p, ch] = acc[ch] / (n_time - 1)
        out[p, R_ITER] = n_iter
        out[p, R_MAXIT] = max_it
        out[p, R_NOTCONV] = n_nc
        out[p, R_LIMITED] = n_lim
        out[p, R_DEGEN] = n_deg
        out[p, R_SWEEPS] = n_sw
