"""The kinematic parameters of one wing pair (thesis 3.1.2, Eqs. 3-4..3-6): one declaration.

Each parameter has its position in the parameter vector, its case key (with the unit suffix), its
symbol, its unit in case files, the factor from case units to SI, the allowed range (case units),
a plot label, and the field's name for it. The case schema, the engine's packing, the NumPy
reference, the bench, the plots and the docs read this table; the kernels read the named index
constants (`I_FREQUENCY`, ...). Plain data, standard library only: the kernels import it too.

Thesis terms and the field's (Ellington 1984; Willmott & Ellington 1997): weaving angle phi = the
stroke (positional) angle; flapping angle theta = the deviation (elevation) angle; pitching angle
eta = the rotation (feathering) angle. Amplitudes are semi-amplitudes (half the peak-to-peak).
"""
from __future__ import annotations

from dataclasses import dataclass
import math

DEG = math.pi / 180.0


@dataclass(frozen=True)
class KinematicParameter:
    index: int  # position in one pair's parameter vector
    name: str  # thesis term, as in model/engine code
    key: str  # case key (unit suffix)
    symbol: str  # thesis symbol
    unit: str  # unit in case files ("Hz", "deg", "" for dimensionless)
    si_factor: float  # case unit -> SI
    lower: float  # allowed range, case units
    upper: float
    label: str  # plot label (matplotlib mathtext)
    field_term: str  # the field's name of the quantity
    lower_open: bool = False
    upper_open: bool = False
    choices: tuple = ()  # an integer parameter's allowed values (N)
    default: float | None = None  # case units; None: the key must be given

    @property
    def integer(self) -> bool:
        return bool(self.choices)

    @property
    def math_symbol(self) -> str:
        """The plot label without its unit (e.g. for tick labels)."""
        return self.label.split(" (")[0]

    def check(self, value) -> tuple[bool, str]:
        """(ok, message) for a value in case units."""
        if self.choices:
            return value in self.choices, "must be one of " + ", ".join(repr(v) for v in self.choices)
        ok = ((value > self.lower if self.lower_open else value >= self.lower)
              and (value < self.upper if self.upper_open else value <= self.upper))
        if self.upper == math.inf:  # one-sided: "must be > 0" (finite values only reach the check)
            return ok, f"must be {'>' if self.lower_open else '>='} {self.lower:g}"
        lo, hi = ("(" if self.lower_open else "["), (")" if self.upper_open else "]")
        return ok, f"must be in {lo}{self.lower:g}, {self.upper:g}{hi}"


_P = KinematicParameter
PARAMETERS = (
    _P(0, "frequency", "frequency_hz", "f", "Hz", 1.0, 0.0, math.inf, r"$f$ (Hz)", "wingbeat frequency",
       lower_open=True, upper_open=True),
    _P(1, "stroke_plane_angle", "stroke_plane_angle_deg", "beta", "deg", DEG, -90.0, 90.0,
       r"$\beta$ (°)", "stroke-plane angle (from horizontal)"),
    _P(2, "weaving_amplitude", "weaving_amplitude_deg", "phi_m", "deg", DEG, 0.0, 90.0, r"$\phi_m$ (°)",
       "stroke-angle semi-amplitude (half the stroke amplitude)"),
    _P(3, "flapping_amplitude", "flapping_amplitude_deg", "theta_m", "deg", DEG, 0.0, 90.0,
       r"$\theta_m$ (°)", "deviation-angle semi-amplitude"),
    _P(4, "pitching_amplitude", "pitching_amplitude_deg", "eta_m", "deg", DEG, 0.0, 180.0, r"$\eta_m$ (°)",
       "rotation-angle semi-amplitude"),
    _P(5, "weaving_offset", "weaving_offset_deg", "phi_0", "deg", DEG, -90.0, 90.0, r"$\phi_0$ (°)",
       "mean stroke angle", default=0.0),
    _P(6, "flapping_offset", "flapping_offset_deg", "theta_0", "deg", DEG, -90.0, 90.0, r"$\theta_0$ (°)",
       "mean deviation angle", default=0.0),
    _P(7, "pitching_offset", "pitching_offset_deg", "eta_0", "deg", DEG, -180.0, 180.0, r"$\eta_0$ (°)",
       "mean rotation angle", default=0.0),
    _P(8, "weaving_phase", "weaving_phase_deg", "Phi_phi", "deg", DEG, -360.0, 360.0, r"$\Phi_\phi$ (°)",
       "stroke-angle phase", default=0.0),
    _P(9, "flapping_phase", "flapping_phase_deg", "Phi_theta", "deg", DEG, -360.0, 360.0,
       r"$\Phi_\theta$ (°)", "deviation-angle phase", default=0.0),
    _P(10, "pitching_phase", "pitching_phase_deg", "Phi_eta", "deg", DEG, -360.0, 360.0, r"$\Phi_\eta$ (°)",
       "rotation-angle phase", default=0.0),
    _P(11, "weaving_shape_K", "weaving_shape_K", "K", "", 1.0, 0.0, 1.0, r"$K$",
       "stroke waveform: sinusoidal (K -> 0) to triangular (K -> 1)", lower_open=True),
    _P(12, "flapping_multiplier_N", "flapping_multiplier_N", "N", "", 1.0, 1.0, 2.0, r"$N$",
       "deviation frequency multiplier: 1 oval, 2 figure-of-eight", choices=(1, 2)),
    _P(13, "pitching_shape_C_eta", "pitching_shape_C_eta", "C_eta", "", 1.0, 0.0, math.inf, r"$C_\eta$",
       "rotation waveform: sinusoidal (C_eta -> 0) to square (large C_eta)", lower_open=True, upper_open=True),
)
N_PARAMETERS = len(PARAMETERS)
PARAMETER_NAMES = tuple(p.name for p in PARAMETERS)
PARAMETER_KEYS = tuple(p.key for p in PARAMETERS)
BY_KEY = {p.key: p for p in PARAMETERS}
BY_NAME = {p.name: p for p in PARAMETERS}
ANGLE_PARAMETERS = tuple(p.index for p in PARAMETERS if p.unit == "deg")  # radians inside, degrees in cases
assert all(p.index == i for i, p in enumerate(PARAMETERS))

# The field's names of the 14 keys (Ellington 1984; Willmott & Ellington 1997), accepted in cases:
# alias -> (case key, factor: case value = factor * alias value, what it is). The field's amplitudes
# are peak to peak (the stroke amplitude Phi), the thesis's semi-amplitudes half of them.
FIELD_ALIASES = {
    "wingbeat_frequency_hz": ("frequency_hz", 1.0, "wingbeat frequency"),
    "stroke_amplitude_deg": ("weaving_amplitude_deg", 0.5, "stroke amplitude Phi, peak to peak"),
    "deviation_amplitude_deg": ("flapping_amplitude_deg", 0.5, "deviation amplitude, peak to peak"),
    "rotation_amplitude_deg": ("pitching_amplitude_deg", 0.5, "rotation amplitude, peak to peak"),
    "mean_stroke_angle_deg": ("weaving_offset_deg", 1.0, "mean stroke angle"),
    "mean_deviation_angle_deg": ("flapping_offset_deg", 1.0, "mean deviation angle"),
    "mean_rotation_angle_deg": ("pitching_offset_deg", 1.0, "mean rotation angle"),
    "stroke_phase_deg": ("weaving_phase_deg", 1.0, "stroke-angle phase"),
    "deviation_phase_deg": ("flapping_phase_deg", 1.0, "deviation-angle phase"),
    "rotation_phase_deg": ("pitching_phase_deg", 1.0, "rotation-angle phase"),
}
assert all(target in {p.key for p in PARAMETERS} for target, _, _ in FIELD_ALIASES.values())

# Named indices into one pair's parameter vector (kernels, reference, engine).
(I_FREQUENCY, I_STROKE_PLANE, I_WEAVING_AMPLITUDE, I_FLAPPING_AMPLITUDE, I_PITCHING_AMPLITUDE,
 I_WEAVING_OFFSET, I_FLAPPING_OFFSET, I_PITCHING_OFFSET, I_WEAVING_PHASE, I_FLAPPING_PHASE,
 I_PITCHING_PHASE, I_WEAVING_SHAPE_K, I_FLAPPING_MULTIPLIER_N, I_PITCHING_SHAPE_C_ETA) = range(N_PARAMETERS)


def to_si(values_case_units):
    """A sequence of N_PARAMETERS values in case units -> list in SI (radians, Hz)."""
    return [float(v) * p.si_factor for p, v in zip(PARAMETERS, values_case_units)]


def to_case_units(values_si) -> dict:
    """One pair's parameter vector in SI -> {case key: value in case units} (N as an int)."""
    out = {}
    for p in PARAMETERS:
        v = float(values_si[p.index]) / p.si_factor
        out[p.key] = int(round(v)) if p.integer else v
    return out


# ----------------------------------------------------------------------------------------------
# Forms of one pair's kinematics (the math: taichi_flap/model/kinematic_forms.py; keys: docs/CASES.md)
#
# Every form's vector starts with the frequency and the stroke-plane angle (I_FREQUENCY,
# I_STROKE_PLANE), so the time grid and the frames are those of PARAMETERS. The Fourier form then
# holds, per angle (weaving phi, flapping theta, pitching eta, in this order), the mean and n
# harmonics: kernel vector [x0, a1, b1, ..., an, bn] (rad) of
#     x(t) = x0 + sum_k a_k cos(2 pi k f t) + b_k sin(2 pi k f t) = x0 + sum_k X_k cos(2 pi k f t + delta_k),
# a_k = X_k cos(delta_k), b_k = -X_k sin(delta_k). A case gives (X_k, delta_k) ("amplitude_phase") or
# (a_k, b_k) ("cos_sin"); its case-unit vector has the same slots in the same order.


@dataclass(frozen=True)
class KinematicForm:
    name: str  # the case's `form:` value
    code: int  # kernel code (compile-time, ti.static)
    meaning: str


FORMS = (
    KinematicForm("parameters_14", 0, "the thesis's 14 parameters (Eqs. 3-4..3-6)"),
    KinematicForm("fourier", 1, "a Fourier series per angle, any number of harmonics"),
    KinematicForm("time_series", 1, "a table of the three angles over one cycle, interpolated by its "
                                    "trigonometric interpolant (evaluated as that Fourier series)"),
)
FORM = {f.name: f for f in FORMS}
FORM_PARAMETERS_14 = FORM["parameters_14"].code
FORM_FOURIER = FORM["fourier"].code
SERIES_ANGLES = ("weaving", "flapping", "pitching")  # thesis terms of phi, theta, eta
SERIES_FIELD_TERMS = ("stroke", "deviation", "rotation")
SERIES_SYMBOLS = ("phi", "theta", "eta")
SERIES_COEFFICIENTS = ("amplitude_phase", "cos_sin")
SERIES_RANGE_DEG = 360.0  # |mean|, |X_k|, |a_k|, |b_k| <= 360 deg; phases in [-360, 360] deg


def _series_parameter(index, angle, part, k, field):
    sym = SERIES_SYMBOLS[SERIES_ANGLES.index(angle)]
    if part == "mean":
        return _P(index, f"{angle}_mean", f"{angle}_mean_deg", f"{sym}_0", "deg", DEG, -SERIES_RANGE_DEG,
                  SERIES_RANGE_DEG, rf"$\{sym}_0$ (°)", f"mean {field} angle")
    lower = 0.0 if part == "amplitude" else -SERIES_RANGE_DEG
    meaning = {"amplitude": "semi-amplitude", "phase": "phase delta", "cos": "cosine coefficient a",
               "sin": "sine coefficient b"}[part]
    return _P(index, f"{angle}_{part}_{k}", f"{angle}_{part}_{k}_deg", f"{sym}_{part}_{k}", "deg", DEG, lower,
              SERIES_RANGE_DEG, rf"$\{sym}$ {part} {k} (°)", f"{field} angle, harmonic {k}: {meaning}")


@dataclass(frozen=True)
class PairLayout:
    """How one wing pair's kinematics are given: its form, and for a series the number of harmonics
    per angle and the coefficients the case gives. `parameters` are the slots of its vector (case
    keys, units, ranges), `width` its length; `to_kernel` / `from_kernel` convert case units <-> the
    kernels' SI vector (the identity times the unit factors for the 14 parameters)."""
    form: str = "parameters_14"
    harmonics: tuple = ()  # series: (n_weaving, n_flapping, n_pitching)
    coefficients: str = "amplitude_phase"  # series: how the case gives them (SERIES_COEFFICIENTS)

    def __post_init__(self):
        assert self.form in FORM, self.form
        assert self.coefficients in SERIES_COEFFICIENTS, self.coefficients
        if self.code == FORM_FOURIER:
            assert len(self.harmonics) == 3 and all(int(n) >= 0 for n in self.harmonics), self.harmonics

    @property
    def code(self) -> int:
        return FORM[self.form].code

    @property
    def parameters(self) -> tuple:
        if self.code == FORM_PARAMETERS_14:
            return PARAMETERS
        parts = ("amplitude", "phase") if self.coefficients == "amplitude_phase" else ("cos", "sin")
        out = [PARAMETERS[I_FREQUENCY], PARAMETERS[I_STROKE_PLANE]]
        for angle, field, n in zip(SERIES_ANGLES, SERIES_FIELD_TERMS, self.harmonics):
            out.append(_series_parameter(len(out), angle, "mean", 0, field))
            for k in range(1, int(n) + 1):
                for part in parts:
                    out.append(_series_parameter(len(out), angle, part, k, field))
        return tuple(out)

    @property
    def width(self) -> int:
        return N_PARAMETERS if self.code == FORM_PARAMETERS_14 else 2 + sum(1 + 2 * int(n) for n in self.harmonics)

    @property
    def keys(self) -> tuple:
        return tuple(p.key for p in self.parameters)

    def __hash__(self):  # frozen dataclass of hashable fields; explicit for the kernels' template cache
        return hash((self.form, tuple(self.harmonics), self.coefficients))

    def series_offsets(self) -> tuple:
        """Column of each angle's x0 in the vector (series forms)."""
        out, col = [], 2
        for n in self.harmonics:
            out.append(col)
            col += 1 + 2 * int(n)
        return tuple(out)

    def _pairs(self):
        """(amplitude column, phase column) of every harmonic (series forms)."""
        return [(off + 2 * k - 1, off + 2 * k) for off, n in zip(self.series_offsets(), self.harmonics)
                for k in range(1, int(n) + 1)]

    def to_kernel(self, values):
        """(..., width) in case units (deg, Hz) -> the kernels' vector (rad, Hz)."""
        import numpy as np

        v = np.asarray(values, dtype=float)
        out = v * np.array([p.si_factor for p in self.parameters])
        if self.code == FORM_FOURIER and self.coefficients == "amplitude_phase":
            for ia, ip in self._pairs():
                amp, ph = out[..., ia].copy(), out[..., ip].copy()
                out[..., ia], out[..., ip] = amp * np.cos(ph), -amp * np.sin(ph)
        return out

    def from_kernel(self, values):
        """Inverse of to_kernel (phases in (-180, 180] deg, amplitudes >= 0)."""
        import numpy as np

        out = np.array(values, dtype=float)
        if self.code == FORM_FOURIER and self.coefficients == "amplitude_phase":
            for ia, ip in self._pairs():
                a, b = out[..., ia].copy(), out[..., ip].copy()
                out[..., ia], out[..., ip] = np.hypot(a, b), np.arctan2(-b, a)
        return out / np.array([p.si_factor for p in self.parameters])


PARAMETERS_14 = PairLayout()


def split_pairs(params, layouts) -> list:
    """The concatenated parameter vector -> one vector per pair (each its layout's width; the last
    takes the rest), as slices (views of a NumPy array)."""
    out, start = [], 0
    for i, layout in enumerate(layouts):
        end = None if i == len(layouts) - 1 else start + layout.width
        out.append(params[start:end])
        start += layout.width
    return out
