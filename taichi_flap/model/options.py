"""The model options: one declaration of every reading of the thesis that is a setting.

Each option has a name (the key under `model:` in a case), its allowed values (the default first),
the integer code of each value in the kernels, and a one-line meaning with the equation it reads.
The case schema, `model.ModelOptions` (defaults), the engine's packing of the option codes, the
kernels (named constants compared under `ti.static`), the NumPy reference and the tests all read
this table. Plain data, standard library only: the kernels import it too.
"""
from __future__ import annotations

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class Option:
    name: str
    values: tuple  # allowed values; values[0] is the default
    meaning: str  # what the option reads, with the equation number (docs/MODEL.md)
    codes: tuple = ()  # kernel integer code of each value; () -> 0, 1, 2, ... in the order of values

    @property
    def default(self):
        return self.values[0]

    @property
    def kind(self) -> str:
        v = self.values[0]
        return "bool" if isinstance(v, bool) else "int" if isinstance(v, int) else "str"

    def code(self, value) -> int:
        """The kernel's integer code of `value` (ValueError names the allowed values)."""
        for v, c in zip(self.values, self.codes or range(len(self.values))):
            if v == value and type(v) is type(value):
                return int(c)
        raise ValueError(f"option {self.name!r}: {value!r} is not one of {self.values}")


OPTIONS = (
    Option("induced_flow", ("momentum", "thesis", "off"),
           "induced flow: momentum balance of each annulus of the swept disc, additive and cycle-mean "
           "(Eqs. M-1..M-8), the thesis's axial and tangential (in-plane) induction factors a, a′ (Eqs. 3-29..3-44), or none",
           codes=(2, 1, 0)),
    Option("tip_loss", (True, False),
           "Prandtl tip loss: F_m of Eqs. 3-37, 3-38 (thesis) or F of Eq. M-4 (momentum)", codes=(1, 0)),
    Option("slipstream_coupling", (True, False),
           "tandem wings: the hindwing sees the forewing's induced flow (Eq. 3-44 thesis, Eq. M-8 momentum)",
           codes=(1, 0)),
    Option("disc_area", ("swept", "full"),
           "momentum: each pair's actuator disc is the area its wings sweep, Phi R^2, or the full pi R^2 (Eq. M-1)"),
    Option("induced_direction", ("vertical", "stroke_normal"),
           "momentum: the induced flow goes straight down, or along the stroke-plane normal (Eq. M-5)"),
    Option("frame_order", ("eq_3_21", "printed"),
           "stroke-plane -> wing rotation: R_theta(-theta) R_phi as Eq. 3-21 implies, or R_phi R_theta as printed"),
    Option("angle_of_attack", ("velocity", "printed"),
           "alpha from the blade-frame velocity (u, v), or eta - psi as printed in Eq. 3-28"),
    Option("flight_direction", ("-y", "+y"), "flight velocity along -y or +y of the earth frame (Eq. 3-12)"),
    Option("power_pairing", ("rigid_body", "thesis"),
           "exact rigid-body power -M.Omega_wing, or Eqs. 3-23/3-24 as printed (M_x Om_eta + ...)"),
    Option("negative_power", ("abs", "positive_part"),
           "cycle mean of |P| (negative work lost as heat) or of max(P, 0) (no cost for negative work)"),
    Option("power_quadrature", ("interpolant", "trapezoid"),
           "cycle mean of the treated power (|P| or max(P, 0), negative_power): the exact mean of the treatment of "
           "P's linear interpolant between the time samples, each zero crossing placed between its two samples "
           "(smooth in the parameters), or the trapezoidal rule on the treated samples (section 11; a kink in the "
           "parameters wherever a sample changes sign)"),
    Option("wing_inertia", ("dalembert", "eq_3_15"),
           "wing inertia as -m a (d'Alembert) or Eq. 3-15 with flapping-only velocities", codes=(1, 0)),
    Option("pitch_phase_sign", (1, -1), "sign of the pitch phase in Eq. 3-6 (sin(2 pi f t + s Phi_eta))",
           codes=(1, -1)),
    Option("derivatives", ("finite_difference", "analytic"),
           "angle rates by the thesis's finite differences (Eqs. 3-9..3-11) or exactly"),
    Option("coefficients", ("robofly_deinduced", "thesis", "dickinson_1999", "sinusoidal", "table"),
           "steady C_L(alpha), C_D(alpha): section coefficients de-induced from the robofly with the momentum "
           "inflow (Eq. M-9, section 8b; pairs with induced_flow momentum), the thesis's C_t sin 2alpha and "
           "C_D0 cos^2 + C_D90 sin^2 (Eqs. 3-33, 3-34), the revolving-wing fits of Dickinson, Lehmann & Sane "
           "1999, the peer's 1.2 sin 2alpha and 0.4 + 2 sin^2 alpha, or a table in alpha (model.coefficient_table)"),
    Option("rotational_force", ("thin_airfoil", "thesis_printed"),
           "rotational circulation of Eq. 3-17: thin-airfoil theory for a plate pitching about the axis "
           "x0 (wing.rotation_axis), Gamma_r = -1/2 2 pi (3/4 - x0_lead) eta_dot c^2 with x0_lead from the "
           "edge that leads (same sense as the translational term), or +1/2 C_r eta_dot c^2 as printed"),
)
OPTION = {o.name: o for o in OPTIONS}

# Named kernel codes (compared under ti.static in kernels/bemt.py); one per non-trivial value.
FRAME_ORDER_PRINTED = OPTION["frame_order"].code("printed")
ANGLE_OF_ATTACK_PRINTED = OPTION["angle_of_attack"].code("printed")
FLIGHT_DIRECTION_PLUS_Y = OPTION["flight_direction"].code("+y")
POWER_PAIRING_RIGID_BODY = OPTION["power_pairing"].code("rigid_body")
NEGATIVE_POWER_POSITIVE_PART = OPTION["negative_power"].code("positive_part")
POWER_QUADRATURE_TRAPEZOID = OPTION["power_quadrature"].code("trapezoid")
WING_INERTIA_EQ_3_15 = OPTION["wing_inertia"].code("eq_3_15")
DERIVATIVES_FINITE_DIFFERENCE = OPTION["derivatives"].code("finite_difference")
COEFFICIENTS_THESIS = OPTION["coefficients"].code("thesis")
COEFFICIENTS_DICKINSON_1999 = OPTION["coefficients"].code("dickinson_1999")
COEFFICIENTS_SINUSOIDAL = OPTION["coefficients"].code("sinusoidal")
COEFFICIENTS_TABLE = OPTION["coefficients"].code("table")
COEFFICIENTS_ROBOFLY_DEINDUCED = OPTION["coefficients"].code("robofly_deinduced")
# The published forms (docs/MODEL.md section 8), alpha in degrees for the fits:
# Dickinson, Lehmann & Sane 1999 (robofly, Science 284:1954): C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20),
# C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82); the peer's (jpecquet/dragonfly-flight-control,
# ../shared/validation/README.md): C_L = 1.2 sin 2 alpha, C_D = 0.4 + 2 sin^2 alpha
DICKINSON_1999_LIFT = (0.225, 1.58, 2.13, -7.20)  # C_L = c0 + c1 sin(c2 alpha_deg + c3)
DICKINSON_1999_DRAG = (1.92, -1.55, 2.04, -9.82)  # C_D = c0 + c1 cos(c2 alpha_deg + c3)
SINUSOIDAL_LIFT = 1.2  # C_L = 1.2 sin 2 alpha
# coefficients robofly_deinduced (docs/MODEL.md section 8b, Eq. M-9): the section coefficients whose revolving
# robofly wing, simulated with the momentum inflow (taichi_flap/tools/robofly.py: fruit-fly tear-drop planform,
# R / c_bar = 2.90, two wings, Phi = pi, tip loss), reproduces Dickinson, Lehmann & Sane's measured C_L, C_D
# (least squares over alpha = 0..90 deg in 1 deg steps; FITTED to the robofly only, to no hover case):
# C_L = A sin alpha |cos alpha| (sin^2 alpha + sin^2 s)^(-1/4), C_D = d0 + d1 cos(2 |alpha| + d3). Above the
# small angle s the lift is A |sin a|^(1/2) |cos a| sgn a; below it the slope is finite, A / sqrt(sin s)
# (18 /rad), where the form before issue 19's eighth round (s = 0: A = 3.406, d0 = 1.865, d1 = -1.5625,
# d3 = -0.1876 deg) had an infinite one. s = 2 deg is a numerical choice, not a fit: the smallest of
# 0, 0.5, 1, 2, 3, 5 deg at which the polish's gradient is resolved at its finite-difference steps on the
# hawk-moth hover (the KKT residual at twice the steps within 2x of the one at the steps, docs/MODEL.md 8b);
# it costs the robofly fit 0.006 in RMS C_L (0.0567 -> 0.0628). The exponents 1/2 and 1 and the drag's
# 2 alpha are fixed so that the kernels evaluate it from sin^2, cos^2 and sin 2 alpha with square roots only
# (no atan2, no pow: free exponents fitted 0.478, 0.882 and 2.037 with an RMS of 0.034 in C_L against 0.057
# for s = 0, at 8 times the evaluation's cost; docs/MODEL.md section 8b)
ROBOFLY_DEINDUCED_SMOOTHING_DEG = 2.0  # s
ROBOFLY_DEINDUCED_SMOOTHING_SQ = math.sin(math.radians(ROBOFLY_DEINDUCED_SMOOTHING_DEG)) ** 2  # sin^2 s
ROBOFLY_DEINDUCED_LIFT = 3.414  # A (fitted with s = 2 deg)
ROBOFLY_DEINDUCED_DRAG = (1.867, -1.5616, -0.2774)  # d0, d1, d3 (degrees; fitted with s = 2 deg)
ROBOFLY_DEINDUCED_DRAG_COS = ROBOFLY_DEINDUCED_DRAG[1] * math.cos(math.radians(ROBOFLY_DEINDUCED_DRAG[2]))  # d1 cos d3
ROBOFLY_DEINDUCED_DRAG_SIN = ROBOFLY_DEINDUCED_DRAG[1] * math.sin(math.radians(ROBOFLY_DEINDUCED_DRAG[2]))  # d1 sin d3
# rotational_force thin_airfoil (docs/MODEL.md section 8): the edge that leads is the one the chordwise
# velocity u points to; within 10 deg of normal incidence (|u| < |w| sin 10 deg, where neither edge leads
# and thin-airfoil theory does not hold) the axis position passes linearly in u through mid-chord, so the
# force is continuous in the flow (a step there stalled the momentum solve of Eq. M-3 on 2.5 % of annuli)
ROTATION_EDGE_BAND = 0.17364817766693033  # sin(10 deg)
SINUSOIDAL_DRAG = (0.4, 2.0)  # C_D = 0.4 + 2 sin^2 alpha
COEFFICIENT_TABLE_MAX_ROWS = 256  # rows of a coefficient table the kernels hold

# -- numerical settings of the method, shared by the kernels and the reference (settings, not physics
# that the two implementations cross-check)
HISTORY_STATION = 0.75  # the per-step histories are recorded at this fraction of the span (75 %)
MOMENTUM_BRACKET = 0.5 * math.pi * (1.0 - 1e-6)  # ends of the inflow-angle bracket, tan = ±6.4e5 (docs/MODEL.md 6b)
DEGENERATE_EPSILON = 1e-12  # |sin psi| or |cos psi| below it: the thesis's momentum relations are 0/0 (section 6)
# the momentum solve's coarse start (docs/MODEL.md 6b): the sub-grid of every m-th step keeps at least
# this many intervals of the cycle; the full grid's second point overshoots the predicted root by this fraction
COARSE_MIN_INTERVALS = 100
COARSE_OVERSHOOT = 0.1
STILL_ELEMENT_SPEED = 1e-12  # m/s: an element slower than this is still (no flapping, no flight): v = 0 (6b)


def history_element(n_span: int) -> int:
    """The span element of the per-step histories: floor(HISTORY_STATION n_span)."""
    return int(math.floor(HISTORY_STATION * n_span))
INDUCED_FLOW_THESIS = OPTION["induced_flow"].code("thesis")
INDUCED_FLOW_MOMENTUM = OPTION["induced_flow"].code("momentum")
DISC_AREA_FULL = OPTION["disc_area"].code("full")
INDUCED_DIRECTION_STROKE_NORMAL = OPTION["induced_direction"].code("stroke_normal")
ON = 1  # code of True for the boolean options

# Case files written before the momentum model say `induced_flow: true / false`; they are read as
# the readings those words meant then (a notice names the new values, docs/MODEL.md section 6b).
INDUCED_FLOW_BOOLEANS = {True: "thesis", False: "off"}


# Engine settings (not physics): the Taichi backend (gpu falls back to the CPU where none exists) and
# the floating-point precision; the first of each is the default (case key engine.arch / precision).
ARCHES = ("cpu", "gpu")
PRECISIONS = ("f64", "f32")


def non_default_variants():
    """(name, value) for every allowed value of every option other than its default (tests)."""
    return [(o.name, v) for o in OPTIONS for v in o.values[1:]]
