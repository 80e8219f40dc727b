"""Insects, wing shapes and model settings of thesis Chapter 3 (data and geometry only).

Everything here is plain data in SI units (radians, metres, kilograms, seconds) plus the wing
geometry of 3.1.1. The engine (Taichi) and the NumPy reference both take these objects; the
reference recomputes the geometry itself so that the two implementations stay independent.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, asdict, replace
import math

import numpy as np

from .options import COEFFICIENT_TABLE_MAX_ROWS, OPTION, OPTIONS

AIR_DENSITY = 1.225  # kg/m^3 (3.1.4)
GRAVITY = 9.81  # m/s^2 (Eq. 3-20)
WINGS_PER_PAIR = 2  # N_wing in Eq. 3-20
SECTION_LIFT_SLOPE = 2.0 * math.pi  # a_0 of Eq. 3-19 (thin aerofoil); C_t = a_0 / 2 with the momentum inflow (Eq. M-0)

# Hawk-moth real wing, Eq. 3-2 / Table 3-2: coefficients a..e (ascending powers of r_hat).
HAWKMOTH_UPPER = (0.0558, 0.4099, 0.4396, -0.6422, 0.0)
HAWKMOTH_LOWER = (
    (0.37, (-0.2001, -1.9499, 7.5672, -14.2696, 15.2123)),  # r_hat < 0.37
    (0.61, (-0.6591, 3.4988, -10.5598, 9.8870, 0.0)),  # 0.37 <= r_hat < 0.61
    (math.inf, (-0.7647, 3.1200, -5.2961, 3.2217, 0.0)),  # r_hat >= 0.61
)
# Dragonfly real wings, Eq. 3-3 / Table 3-3: (upper edge, lower edge) coefficients a..f.
DRAGONFLY_EDGES = {
    "dragonfly_forewing_real": ((0.0154, 0.4146, -0.4984, -2.6774, 6.7850, -4.0250),
                                (-0.0273, -1.0711, 3.1849, -5.5107, 5.2309, -1.8304)),
    "dragonfly_hindwing_real": ((0.0321, -0.0206, 0.9173, -4.0000, 6.8385, -3.7509),
                                (-0.0144, -2.6763, 7.6848, -8.9040, 4.5981, -0.7086)),
}
AREA_QUADRATURE_POINTS = 100_000

SHAPES = ("tear_drop", "hawkmoth_real", "dragonfly_forewing_real", "dragonfly_hindwing_real", "table")
REAL_WING_SCALINGS = ("mean_chord", "span")  # a real wing's outline scaled to the mean chord or to the span


@dataclass(frozen=True)
class Wing:
    """One wing of a pair (Appendix A, Tables 3-1, 3-4). SI units."""

    span: float  # R, m
    mean_chord: float  # c_bar, m
    mass: float  # m_wing, kg (one wing)
    thickness: float = 1e-4  # b_t, m (not given in the thesis; docs/MODEL.md section 2)
    shape: str = "tear_drop"
    chord_table_span: tuple = ()  # r_hat, for shape "table"
    chord_table_chord: tuple = ()  # c/R, for shape "table"
    real_wing_scaling: str = REAL_WING_SCALINGS[0]  # one of REAL_WING_SCALINGS
    drag_coefficient_0: float = 0.07  # C_D(0)
    drag_coefficient_90: float = 3.06  # C_D(pi/2)
    rotational_coefficient: float = math.pi  # C_r (Eq. 3-17 as printed: rotational_force thesis_printed)
    rotation_axis: float = 0.25  # x0, pitch axis as a chord fraction from the leading edge (rotational_force thin_airfoil)
    translational_coefficient: float | None = None  # C_t; None -> Eq. 3-19
    viscous_torque_mu1: float = 0.2  # mu_1 (Eq. 3-22)
    viscous_torque_mu2: float = 0.2  # mu_2


@dataclass(frozen=True)
class InductionSettings:
    """Fixed-point solve of 3.2.3 (docs/MODEL.md section 6)."""

    max_iterations: int = 50
    tolerance: float = 1e-3
    tolerance_floor: float = 1e-2
    initial: float = 0.01
    limit: float = 0.7


@dataclass(frozen=True)
class CoefficientTable:
    """C_L, C_D at angles of attack alpha_deg in [0, 90] (coefficients: table, docs/MODEL.md section 8):
    linear in between; for negative alpha C_L is odd and C_D even (the wing seen from its other side)."""

    alpha_deg: tuple = ()  # strictly increasing, from 0 to 90
    lift: tuple = ()  # C_L(alpha)
    drag: tuple = ()  # C_D(alpha)

    def __post_init__(self):
        a = self.alpha_deg
        if not a:
            return
        if not (len(a) == len(self.lift) == len(self.drag) >= 2):
            raise ValueError("coefficient_table: alpha_deg, lift and drag must be lists of one length (at least 2)")
        if len(a) > COEFFICIENT_TABLE_MAX_ROWS:
            raise ValueError(f"coefficient_table: at most {COEFFICIENT_TABLE_MAX_ROWS} rows")
        if a[0] != 0 or a[-1] != 90 or any(y <= x for x, y in zip(a, a[1:])):
            raise ValueError("coefficient_table: alpha_deg must increase strictly from 0 to 90")
        if not all(math.isfinite(v) for v in (*self.lift, *self.drag)):
            raise ValueError("coefficient_table: lift and drag must be finite")


@dataclass(frozen=True)
class MomentumSettings:
    """Numbers of the momentum induced flow (docs/MODEL.md section 6b)."""

    wake_factor: float = 1.0  # tandem: the hindwing sees m x the forewing's v_k, 1 (disc) <= m <= 2 (developed wake), Eq. M-8
    tolerance: float = 1e-10  # bracket width in the inflow angle phi = atan(v/U), rad, Eq. M-3
    max_iterations: int = 100  # false-position steps per annulus and phase (coarse start, full grid; 1-8 are used)
    # the balance's cycle mean of T_BE (Eq. M-2) over every m-th step, m the largest divisor of the
    # n_time - 1 intervals that leaves at least this many (reference_momentum.balance_stride); a value
    # >= n_time - 1 takes every step. 300: L/W within 6e-6 and P/W within 7e-7 (relative) of the
    # every-step balance at 100 x 1000, for 23 % less evaluation time (docs/MODEL.md 6b)
    balance_min_intervals: int = 300


@dataclass(frozen=True)
class ModelOptions:
    """Every reading of the thesis that is a setting (docs/MODEL.md): one field per option of
    taichi_flap.model.options, whose first allowed value is the default. The field order is that of the
    settings written to summary.json."""

    induced_flow: str = OPTION["induced_flow"].default
    tip_loss: bool = OPTION["tip_loss"].default
    frame_order: str = OPTION["frame_order"].default
    angle_of_attack: str = OPTION["angle_of_attack"].default
    flight_direction: str = OPTION["flight_direction"].default
    power_pairing: str = OPTION["power_pairing"].default
    negative_power: str = OPTION["negative_power"].default
    power_quadrature: str = OPTION["power_quadrature"].default
    wing_inertia: str = OPTION["wing_inertia"].default
    pitch_phase_sign: int = OPTION["pitch_phase_sign"].default
    derivatives: str = OPTION["derivatives"].default
    slipstream_coupling: bool = OPTION["slipstream_coupling"].default
    coefficients: str = OPTION["coefficients"].default
    disc_area: str = OPTION["disc_area"].default
    induced_direction: str = OPTION["induced_direction"].default
    rotational_force: str = OPTION["rotational_force"].default
    induction: InductionSettings = field(default_factory=InductionSettings)
    momentum: MomentumSettings = field(default_factory=MomentumSettings)
    coefficient_table: CoefficientTable = field(default_factory=CoefficientTable)  # coefficients: table

    def __post_init__(self):
        if self.coefficients == "table" and not self.coefficient_table.alpha_deg:
            raise ValueError("coefficients 'table' needs a coefficient_table (alpha_deg, lift, drag)")

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def induced(self) -> bool:
        """Whether an induced-flow model is on (`induced_flow` other than 'off')."""
        return self.induced_flow != "off"

    def with_induction(self) -> "ModelOptions":
        """These options with induced flow on: the chosen model, or the default model where it is off."""
        return self if self.induced else replace(self, induced_flow=OPTION["induced_flow"].default)


assert {f.name for f in fields(ModelOptions)} == {o.name for o in OPTIONS} | {"induction", "momentum",
                                                                            "coefficient_table"}, \
    "ModelOptions has one field per option of taichi_flap.model.options"


@dataclass(frozen=True)
class Body:
    """The insect's body: its parasite drag D_body = 1/2 rho V^2 S C_D in forward flight
    (docs/MODEL.md section 14). SI units. Give either the parasite drag area S*C_D (`drag_area`),
    or a reference area (frontal or wetted, the one the drag coefficient refers to) and the drag
    coefficient; `source` names where the numbers come from (written to summary.json)."""

    frontal_area: float | None = None  # S_frontal, m^2 (C_D based on the frontal area)
    wetted_area: float | None = None  # S_wetted, m^2 (C_D based on the wetted area)
    drag_coefficient: float | None = None  # C_D,body of the area given
    drag_area: float | None = None  # S*C_D, m^2 (parasite drag area; instead of an area and C_D)
    source: str = ""

    def __post_init__(self):
        areas = [a for a in (self.frontal_area, self.wetted_area) if a is not None]
        if self.drag_area is not None:
            if areas or self.drag_coefficient is not None:
                raise ValueError("body: give drag_area alone, or an area (frontal or wetted) with drag_coefficient")
        elif len(areas) != 1 or self.drag_coefficient is None:
            raise ValueError("body: give drag_area, or one area (frontal_area or wetted_area) with drag_coefficient")

    @property
    def parasite_drag_area(self) -> float:
        """S*C_D, m^2."""
        if self.drag_area is not None:
            return float(self.drag_area)
        area = self.frontal_area if self.frontal_area is not None else self.wetted_area
        return float(area) * float(self.drag_coefficient)


def body_drag(body: Body | None, air_density: float, speed: float) -> float:
    """Parasite drag of the body in forward flight at airspeed V, N: 1/2 rho V^2 S C_D (docs/MODEL.md
    section 14); 0 without a body (the wing-only model of the thesis)."""
    if body is None:
        return 0.0
    return 0.5 * air_density * speed**2 * body.parasite_drag_area


@dataclass(frozen=True)
class Insect:
    """An insect with one wing pair (hawk moth) or two in tandem (dragonfly). SI units.

    `wing` is the (fore)wing pair; `hindwing`, when given, is the second pair in the forewing's
    slipstream (3.2.2). The parameter vector is 14 numbers per pair."""

    body_mass: float  # m_insect, kg
    wing: Wing
    hindwing: Wing | None = None
    body: Body | None = None  # None: no body drag (the thesis's wing-only model)

    @property
    def forewing(self) -> Wing:
        """The forewing pair (or the only pair): `wing`, by the name that pairs with `hindwing`."""
        return self.wing

    @property
    def pairs(self) -> tuple:
        return (self.wing,) if self.hindwing is None else (self.wing, self.hindwing)


@dataclass(frozen=True)
class FlightCondition:
    speed: float = 0.0  # V, m/s (Eq. 3-12): the airspeed along the flight path
    air_density: float = AIR_DENSITY  # rho, kg/m^3
    climb_angle: float = 0.0  # gamma, rad: the path above the horizontal (> 0 climbing, < 0 descending; docs/MODEL.md section 15)

    @property
    def horizontal_speed(self) -> float:
        """V cos(gamma), m/s: along the flight direction (+-y of the earth frame)."""
        return self.speed * math.cos(self.climb_angle)

    @property
    def vertical_speed(self) -> float:
        """V sin(gamma), m/s: the climb rate (up, z of the earth frame)."""
        return self.speed * math.sin(self.climb_angle)


@dataclass(frozen=True)
class Resolution:
    span_elements: int = 100
    time_steps: int = 1000


# ----------------------------------------------------------------------------------------------
# Geometry (3.1.1)


def _poly(coeffs, x):
    return sum(c * x**i for i, c in enumerate(coeffs))


def hawkmoth_normalised_chord(r_hat):
    """Eq. 3-2 / Table 3-2: upper minus lower edge, clipped at 0 where the edges cross."""
    r_hat = np.asarray(r_hat, dtype=float)
    lower = np.empty_like(r_hat)
    done = np.zeros(r_hat.shape, dtype=bool)
    for bound, coeffs in HAWKMOTH_LOWER:
        sel = (~done) & (r_hat < bound)
        lower[sel] = _poly(coeffs, r_hat[sel])
        done |= sel
    return np.maximum(_poly(HAWKMOTH_UPPER, r_hat) - lower, 0.0)


def table_normalised_chord(wing: Wing, r_hat):
    return np.interp(r_hat, np.asarray(wing.chord_table_span), np.asarray(wing.chord_table_chord))


def _normalised_chord(wing: Wing, r_hat):
    if wing.shape == "hawkmoth_real":
        return hawkmoth_normalised_chord(r_hat)
    if wing.shape == "table":
        return table_normalised_chord(wing, r_hat)
    if wing.shape in DRAGONFLY_EDGES:  # Eq. 3-3
        upper, lower = DRAGONFLY_EDGES[wing.shape]
        r_hat = np.asarray(r_hat, dtype=float)
        return np.maximum(_poly(upper, r_hat) - _poly(lower, r_hat), 0.0)
    raise ValueError(f"shape {wing.shape!r} has no normalised-chord function")


def _raw_area_fraction(wing: Wing) -> float:
    """Integral of c_hat over r_hat in [0, 1] (midpoint rule, docs/MODEL.md section 2)."""
    x = (np.arange(AREA_QUADRATURE_POINTS) + 0.5) / AREA_QUADRATURE_POINTS
    return float(np.mean(_normalised_chord(wing, x)))


def chord(wing: Wing, r):
    """Local chord c(r) in metres at radius r (m)."""
    r = np.asarray(r, dtype=float)
    if wing.shape == "tear_drop":  # Eq. 3-1
        return 4.0 * wing.mean_chord / math.pi * np.sqrt(np.maximum(1.0 - (r / wing.span) ** 2, 0.0))
    c = _normalised_chord(wing, r / wing.span) * wing.span
    if wing.real_wing_scaling == "mean_chord":
        c = c * (wing.mean_chord / (wing.span * _raw_area_fraction(wing)))
    return c


def wing_area(wing: Wing) -> float:
    """S of one wing, m^2."""
    if wing.shape == "tear_drop":
        return wing.mean_chord * wing.span
    if wing.real_wing_scaling == "mean_chord":
        return wing.mean_chord * wing.span
    return wing.span**2 * _raw_area_fraction(wing)


def aspect_ratio(wing: Wing) -> float:
    return wing.span**2 / wing_area(wing)


def translational_coefficient(wing: Wing, induced_flow: str = "thesis") -> float:
    """C_t: the case's value; else the section slope a_0/2 with the momentum inflow (Eq. M-0), or
    Eq. 3-19 (extended lifting-line theory) with the thesis's induction or none (docs/MODEL.md 6b)."""
    if wing.translational_coefficient is not None:
        return float(wing.translational_coefficient)
    if induced_flow == "momentum":
        return SECTION_LIFT_SLOPE / 2.0  # Eq. M-0
    ar = aspect_ratio(wing)
    return math.pi * ar / (2.0 * (1.0 + math.sqrt((math.pi * ar / (2.0 * math.pi)) ** 2 + 1.0)))  # Eq. 3-19


def disc_area(wing: Wing, stroke_angle, disc_area_reading: str):
    """A of one pair's actuator disc (Eq. M-1): Phi R^2 with Phi = min(stroke angle, pi) (swept; the
    stroke angle is max - min of phi over the time grid), or pi R^2 (full)."""
    stroke = np.abs(np.asarray(stroke_angle, dtype=float))
    if disc_area_reading == "swept":
        return np.minimum(stroke, math.pi) * wing.span**2
    if disc_area_reading == "full":
        return np.full(stroke.shape, math.pi * wing.span**2)
    raise ValueError(f"unknown disc_area {disc_area_reading!r}")


def span_stations(wing: Wing, n_span: int):
    """Midpoints r_k, their width dr and chords c_k (docs/MODEL.md section 2)."""
    dr = wing.span / n_span
    r = (np.arange(n_span) + 0.5) * dr
    return r, dr, chord(wing, r)


def mass_per_span(wing: Wing, c, dr: float):
    """m' = m_wing c / (sum(c) dr), kg/m at the stations of chord c: the wing's mass spread in
    proportion to the chord, normalised so that sum(m' dr) = m_wing (docs/MODEL.md section 2)."""
    return wing.mass * c / (np.sum(c) * dr)


def radius_of_gyration(wing: Wing) -> float:
    """r_2 = sqrt(int c r^2 dr / S): midpoint rule on the area quadrature's points, S from wing_area."""
    n = AREA_QUADRATURE_POINTS
    r = (np.arange(n) + 0.5) / n * wing.span
    second_moment = float(np.sum(chord(wing, r) * r**2)) * (wing.span / n)
    return math.sqrt(second_moment / wing_area(wing))


def rotational_circulation_coefficients(wing: Wing, rotational_force: str):
    """(K_minus, K_plus): the rotational circulation of Eq. 3-17 is Gamma_r = 1/2 K eta_dot c^2 with
    K = K_minus where the blade-frame velocity u < 0 (the wing's leading edge, on the -y side of the
    blade frame, leads) and K = K_plus where u > 0 (the trailing edge leads), linear in u between
    within 10 deg of normal incidence (options.ROTATION_EDGE_BAND, the kernel). thin_airfoil:
    K = -2 pi (3/4 - x_lead), x_lead = x0 or 1 - x0 from the edge that leads, the sign of the
    translational term -1/2 C_L |w| c; thesis_printed: K = +C_r on both (docs/MODEL.md section 8)."""
    if rotational_force == "thin_airfoil":
        x0 = float(wing.rotation_axis)
        return -2.0 * math.pi * (0.75 - x0), -2.0 * math.pi * (0.75 - (1.0 - x0))
    if rotational_force == "thesis_printed":
        return float(wing.rotational_coefficient), float(wing.rotational_coefficient)
    raise ValueError(f"unknown rotational_force {rotational_force!r}")
