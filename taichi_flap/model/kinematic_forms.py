"""Forms of one wing pair's kinematics: the math of the Fourier-series and time-series forms.

A wing pair's motion is given in one of the forms declared in `taichi_flap.model.parameters.FORMS`:

- ``parameters_14``: the thesis's 14 parameters (Eqs. 3-4..3-6), today's form;
- ``fourier``: a Fourier series per angle, any number of harmonics per angle;
- ``time_series``: a table of the three angles over one cycle, interpolated periodically.

All three start their parameter vector with the frequency f and the stroke-plane angle beta
(slots 0 and 1, as `PARAMETERS`), so the frames and the time grid are the same for every form.

**Fourier convention** (stated once, used everywhere; degrees in cases, radians inside):

    x(t) = x_0 + sum_{k=1..n} [a_k cos(2 pi k f t) + b_k sin(2 pi k f t)]
         = x_0 + sum_{k=1..n} X_k cos(2 pi k f t + delta_k),

with a_k = X_k cos(delta_k), b_k = -X_k sin(delta_k), t from the start of the cycle. This is the
convention of Wang & Russell's tables as re-fitted by jpecquet/dragonfly-flight-control
(`x0 + sum x_k cos(2 pi k f t + delta_k)`). A case may give (amplitude X_k, phase delta_k) or
(cos a_k, sin b_k); the kernels take (x_0, a_1, b_1, ..., a_n, b_n) per angle. X_k is the
semi-amplitude of harmonic k (half its peak-to-peak).

**Time series**: M samples of (phi, theta, eta) over one cycle are turned into the trigonometric
interpolant through every sample (the Fourier series with M unknowns: harmonics 1..ceil(M/2)-1
and, for even M, the cosine of harmonic M/2), so the motion, its velocity and its acceleration
are continuous (C-infinity) and periodic, and the kernels evaluate it as a Fourier series. For
equally spaced samples this is the discrete Fourier transform; unequally spaced samples are
solved exactly (an M x M system), refused when ill-conditioned (then fit a Fourier series with
fewer harmonics, `python -m taichi_flap fit`).

Plain NumPy; no Taichi.
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

DEG = math.pi / 180.0
ANGLES = ("weaving", "flapping", "pitching")  # thesis terms: phi, theta, eta
ANGLE_SYMBOLS = ("phi", "theta", "eta")
FIELD_ANGLE_TERMS = ("stroke", "deviation", "rotation")  # the field's terms (Ellington 1984)


# ----------------------------------------------------------------------------------------------
# Fourier series: coefficient conversions and exact evaluation


def amplitude_phase_to_cos_sin(amplitude, phase):
    """(X_k, delta_k) -> (a_k, b_k) of x = X cos(k w t + delta) = a cos(k w t) + b sin(k w t)."""
    amplitude, phase = np.asarray(amplitude, dtype=float), np.asarray(phase, dtype=float)
    return amplitude * np.cos(phase), -amplitude * np.sin(phase)


def cos_sin_to_amplitude_phase(a, b):
    """(a_k, b_k) -> (X_k >= 0, delta_k in (-pi, pi])."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.hypot(a, b), np.arctan2(-b, a)


def split_coefficients(coefficients):
    """(..., 1 + 2n) [x0, a1, b1, ..., an, bn] -> x0 (...), a (..., n), b (..., n)."""
    c = np.asarray(coefficients, dtype=float)
    return c[..., 0], c[..., 1::2], c[..., 2::2]


def join_coefficients(x0, a, b):
    """Inverse of split_coefficients."""
    x0, a, b = np.asarray(x0, dtype=float), np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    out = np.empty(a.shape[:-1] + (1 + 2 * a.shape[-1],))
    out[..., 0], out[..., 1::2], out[..., 2::2] = x0, a, b
    return out


def fourier_series(coefficients, frequency, t):
    """x, dx/dt, d2x/dt2 of the series at times t.

    coefficients: (P, 1 + 2n) [x0, a1, b1, ...] (any angle unit; rates in that unit per s),
    frequency: (P,) or (P, 1) in Hz, t: (P, T) or (T,) in s. Returns three (P, T) arrays."""
    c = np.atleast_2d(np.asarray(coefficients, dtype=float))
    f = np.asarray(frequency, dtype=float).reshape(-1, 1)
    t = np.atleast_2d(np.asarray(t, dtype=float))
    x0, a, b = split_coefficients(c)
    n = a.shape[-1]
    x = np.broadcast_to(x0[:, None], np.broadcast_shapes(t.shape, (c.shape[0], 1))).copy()
    dx = np.zeros_like(x)
    ddx = np.zeros_like(x)
    for k in range(1, n + 1):
        w = 2.0 * math.pi * k * f  # (P, 1)
        cs, sn = np.cos(w * t), np.sin(w * t)
        ak, bk = a[:, k - 1:k], b[:, k - 1:k]
        x += ak * cs + bk * sn
        dx += w * (-ak * sn + bk * cs)
        ddx += -w * w * (ak * cs + bk * sn)
    return x, dx, ddx


# ----------------------------------------------------------------------------------------------
# Least-squares Fourier fit and trigonometric interpolation (phase = t/T in [0, 1))


def _design(phase, n, nyquist=False):
    """Columns [1, cos 2pi k s, sin 2pi k s (k = 1..n)] (+ cos 2pi (n+1) s when nyquist)."""
    s = np.asarray(phase, dtype=float)
    cols = [np.ones_like(s)]
    for k in range(1, n + 1):
        cols += [np.cos(2.0 * math.pi * k * s), np.sin(2.0 * math.pi * k * s)]
    if nyquist:
        cols.append(np.cos(2.0 * math.pi * (n + 1) * s))
    return np.stack(cols, axis=-1)


def fit_fourier(phase, values, n_harmonics):
    """Least-squares Fourier series [x0, a1, b1, ..., an, bn] of `values` sampled at `phase` = t/T.

    Samples of several cycles fold onto one (phase modulo 1). Needs more samples than unknowns."""
    phase = np.mod(np.asarray(phase, dtype=float), 1.0)
    values = np.asarray(values, dtype=float)
    n = int(n_harmonics)
    if n < 0:
        raise ValueError(f"the number of harmonics must be >= 0, got {n}")
    A = _design(phase, n)
    if A.shape[0] < A.shape[1]:
        raise ValueError(f"{n} harmonics need at least {A.shape[1]} samples, got {A.shape[0]}")
    coeffs, *_ = np.linalg.lstsq(A, values, rcond=None)
    return coeffs


def evaluate_fourier_phase(coefficients, phase):
    """The series at phase = t/T (no rates): for fit errors and plots."""
    c = np.asarray(coefficients, dtype=float)
    return _design(phase, (len(c) - 1) // 2) @ c


def trigonometric_interpolation(phase, values, max_condition=1e8):
    """The periodic trigonometric interpolant through M samples at distinct phases in [0, 1).

    Returns Fourier coefficients [x0, a1, b1, ..., an, bn]; for even M the last harmonic
    n = M/2 has b_n = 0 (its sine vanishes at equally spaced samples, and it is left out
    for any spacing). Exact at every sample; refuses ill-conditioned (clustered) samples."""
    phase = np.mod(np.asarray(phase, dtype=float), 1.0)
    values = np.asarray(values, dtype=float)
    m = len(phase)
    if m < 3:
        raise ValueError(f"a time series needs at least 3 samples per cycle, got {m}")
    if values.shape != (m,):
        raise ValueError(f"{values.size} values for {m} times: every column needs one value per time")
    if len(np.unique(np.round(phase, 12))) != m:
        raise ValueError("two samples fall on the same time of the cycle (t/T modulo 1)")
    even = m % 2 == 0
    n = (m - 1) // 2
    step = np.mod(np.diff(phase), 1.0)
    if np.allclose(step, 1.0 / m, rtol=0.0, atol=1e-9):  # equally spaced: the DFT, O(M log M)
        return _equally_spaced_interpolation(phase[0], values, n, even)
    if m > MAX_UNEVEN_SAMPLES:  # the exact solve is O(M^3): 3000 samples took two minutes
        raise ValueError(f"{m} unequally spaced samples: exact interpolation is limited to {MAX_UNEVEN_SAMPLES} "
                         "(equally spaced samples to any number); resample the table equally, or fit a Fourier "
                         "series with fewer harmonics (python -m taichi_flap fit)")
    A = _design(phase, n, nyquist=even)
    cond = np.linalg.cond(A)
    if not np.isfinite(cond) or cond > max_condition:
        raise ValueError(f"the samples are too unevenly spaced for exact interpolation (condition number "
                         f"{cond:.2g} > {max_condition:.0e}); fit a Fourier series with fewer harmonics instead")
    c = np.linalg.solve(A, values)
    if even:
        c = np.concatenate([c, [0.0]])  # b_{M/2} = 0
    return c


MAX_UNEVEN_SAMPLES = 400  # unequally spaced samples solved exactly (an M x M system)
MAX_TABLE_SAMPLES = 20_000  # rows of a time-series table (checked before the values are read)
MAX_TABLE_BYTES = 2_000_000  # a CSV table's size, checked before it is read


def _equally_spaced_interpolation(s0, values, n, even):
    """The interpolant through M samples at s0 + j/M (j = 0..M-1) from the FFT: the same
    coefficients [x0, a1, b1, ..., an, bn (, a_{M/2}, 0)] as the exact solve, in O(M log M)."""
    m = len(values)
    c = np.fft.rfft(values) / m * np.exp(-2j * math.pi * np.arange(m // 2 + 1) * s0)  # of e^{2 pi i k s}
    out = [c[0].real]
    for k in range(1, n + 1):
        out += [2.0 * c[k].real, -2.0 * c[k].imag]
    if even:  # harmonic M/2: only its cosine (its sine is its cosine times tan at the samples)
        theta = 2.0 * math.pi * (m // 2) * s0
        nyquist = np.fft.rfft(values)[-1].real / m  # the alternating part (-1)^j of the samples
        if abs(math.cos(theta)) < 1e-8:
            raise ValueError("the samples of an even-length table fall on the zeros of its highest cosine "
                             "(shift the table's first time)")
        out += [nyquist / math.cos(theta), 0.0]
    return np.array(out)


# ----------------------------------------------------------------------------------------------
# Time-series tables


def read_time_series(source, time_column=None):
    """A time-series table -> (time values, {angle: values in degrees}, time kind).

    source: a CSV path or text, or a mapping of columns (lists). Columns: the time, `t` (s) or
    `t_over_T` (cycles, also `t/T`), and one column per angle in degrees, named by the thesis
    terms (`weaving_deg`, `flapping_deg`, `pitching_deg`), the field's (`stroke_deg`,
    `deviation_deg`, `rotation_deg`) or the symbols (`phi_deg`, `theta_deg`, `eta_deg`).
    The time kind is "s" or "cycles"."""
    if isinstance(source, dict):
        for k, vals in source.items():
            if not isinstance(vals, (list, tuple)):
                raise ValueError(f"column {k}: must be a list of numbers, got {type(vals).__name__}")
            if len(vals) > MAX_TABLE_SAMPLES:
                raise ValueError(f"column {k}: {len(vals)} values, more than {MAX_TABLE_SAMPLES}")
        columns, text = {str(k): list(vals) for k, vals in source.items()}, False
    else:
        if not (isinstance(source, str) and "\n" in source):
            size = Path(source).stat().st_size  # before reading: no table needs megabytes
            if not Path(source).is_file() or size > MAX_TABLE_BYTES:
                raise ValueError(f"{source}: not a regular file of at most {MAX_TABLE_BYTES} bytes ({size} bytes)")
            try:
                text = Path(source).read_text(encoding="utf-8-sig")
            except UnicodeDecodeError:
                raise ValueError(f"{source}: not a UTF-8 text file") from None
        else:
            text = source
        rows = list(csv.reader(io.StringIO(text)))
        rows = [r for r in rows if r and not r[0].lstrip().startswith("#")]
        if len(rows) < 2:
            raise ValueError("the table needs a header line and rows of samples")
        if len(rows) - 1 > MAX_TABLE_SAMPLES:
            raise ValueError(f"the table has {len(rows) - 1} rows, more than {MAX_TABLE_SAMPLES}")
        header = [h.strip() for h in rows[0]]
        twice = sorted({h for h in header if header.count(h) > 1})
        if twice:
            raise ValueError(f"column {', '.join(twice)} given twice in the header")
        for i, r in enumerate(rows[1:], 1):
            if len(r) != len(header):
                raise ValueError(f"row {i} has {len(r)} cells, the header {len(header)}")
        columns, text = {h: [r[j].strip() for r in rows[1:]] for j, h in enumerate(header)}, True
    lengths = {len(v) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"the columns have different lengths ({', '.join(f'{k}: {len(v)}' for k, v in columns.items())})")
    time_names = {"t": "s", "t_s": "s", "time_s": "s", "t_over_T": "cycles", "t/T": "cycles", "cycles": "cycles"}
    if time_column is None:
        found = [c for c in columns if c in time_names]
        if len(found) != 1:
            raise ValueError(f"a time-series table needs one time column ({', '.join(time_names)}); "
                             f"columns: {', '.join(columns)[:120]}")
        time_column = found[0]
    kind = time_names.get(time_column, "s")
    angles = {}
    for angle, field, sym in zip(ANGLES, FIELD_ANGLE_TERMS, ANGLE_SYMBOLS):
        names = [f"{angle}_deg", f"{angle}_angle_deg", f"{field}_deg", f"{field}_angle_deg", f"{sym}_deg"]
        hit = [n for n in names if n in columns]
        if len(hit) != 1:
            raise ValueError(f"a time-series table needs exactly one column of the {angle} ({field}) angle "
                             f"in degrees, one of {', '.join(names)}; columns: {', '.join(columns)[:120]}")
        angles[angle] = hit[0]
    used = {time_column, *(n for n in columns if any(n == m for m in _angle_names()))}
    extra = [c for c in columns if c not in used]
    if extra:
        raise ValueError(f"unknown column {', '.join(extra)[:120]}: a time-series table holds the time and the "
                         "three angles")

    def numbers(name):  # only once every column is known: a cell is read as a number, never echoed whole
        return np.array([_number(v, name, i, text) for i, v in enumerate(columns[name], 1)], dtype=float)

    angles = {angle: numbers(name) for angle, name in angles.items()}
    t = numbers(time_column)
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("the time column must increase strictly")
    return t, angles, kind


def _number(value, column, row, text=True) -> float:
    """A table cell: a finite int or float (a CSV cell: its text), never a boolean, None or a string
    of a number in a YAML mapping (text=False)."""
    if isinstance(value, str) and text:
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"column {column}, row {row}: not a number") from None
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        x = float(value)
    else:
        raise ValueError(f"column {column}, row {row}: must be a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(x):
        raise ValueError(f"column {column}, row {row}: {value} is not a finite number")
    return x


def _angle_names():
    return [n for angle, field, sym in zip(ANGLES, FIELD_ANGLE_TERMS, ANGLE_SYMBOLS)
            for n in (f"{angle}_deg", f"{angle}_angle_deg", f"{field}_deg", f"{field}_angle_deg", f"{sym}_deg")]


def one_cycle(t, angles, kind, frequency_hz=None, tolerance_deg=1e-6):
    """Phases t/T in [0, 1) of one cycle's samples, the angles there, and the frequency in Hz.

    The cycle is taken from the table: its samples span one cycle, and a last sample at the end
    of the cycle (t_0 + T) must repeat the first (it is then dropped). With the time in seconds
    and no frequency given, the period is the span of the table plus one sample interval when
    the samples are equally spaced and the last one does not repeat the first, or the span
    itself when it does; a given frequency overrides that."""
    t = np.asarray(t, dtype=float)
    angles = {k: np.asarray(v, dtype=float) for k, v in angles.items()}
    closes = all(abs(v[-1] - v[0]) <= tolerance_deg for v in angles.values())
    if kind == "cycles":
        if frequency_hz is None:
            raise ValueError("a table in t/T needs the frequency (frequency_hz)")
        period = 1.0
    elif frequency_hz is not None:
        period = 1.0 / float(frequency_hz)
    else:
        dts = np.diff(t)
        if closes:
            period = t[-1] - t[0]
        elif np.allclose(dts, dts[0], rtol=1e-6):
            period = t[-1] - t[0] + dts[0]
        else:
            raise ValueError("cannot take the cycle from an unequally spaced table whose last sample does not "
                             "repeat the first; give frequency_hz or close the cycle")
        frequency_hz = 1.0 / period
    phase = t / period  # the cycle's time origin is t = 0 of the table
    span = (t[-1] - t[0]) / period
    if span > 1.0 + 1e-9:
        raise ValueError(f"the table spans {span:.6g} cycles; give one cycle (fold several with `fit`)")
    if abs(span - 1.0) <= 1e-9:  # the last sample is the end of the cycle: it must repeat the first
        if not closes:
            bad = [k for k, v in angles.items() if abs(v[-1] - v[0]) > tolerance_deg]
            raise ValueError(f"the last sample ends the cycle but differs from the first in {', '.join(bad)}")
        phase = phase[:-1]
        angles = {k: v[:-1] for k, v in angles.items()}
    return np.mod(phase, 1.0), angles, float(frequency_hz)


def time_series_to_fourier(phase, angles_deg):
    """{angle: samples in deg} at phases -> {angle: Fourier coefficients in deg} (interpolating)."""
    return {k: trigonometric_interpolation(phase, v) for k, v in angles_deg.items()}


# ----------------------------------------------------------------------------------------------
# The thesis form (Eqs. 3-4..3-6), for the fit: angles in degrees at phase t/T


def thesis_angles_deg(values, phase, pitch_phase_sign=1):
    """phi, theta, eta (deg) of the 14-parameter form at phase = t/T; `values`: {case key: value}."""
    w = 2.0 * math.pi * np.asarray(phase, dtype=float)
    K, C, N = values["weaving_shape_K"], values["pitching_shape_C_eta"], values["flapping_multiplier_N"]
    phi = (values["weaving_amplitude_deg"] / math.asin(K) * np.arcsin(K * np.sin(w + values["weaving_phase_deg"] * DEG))
           + values["weaving_offset_deg"])  # Eq. 3-4
    theta = (values["flapping_amplitude_deg"] * np.cos(N * w + values["flapping_phase_deg"] * DEG)
             + values["flapping_offset_deg"])  # Eq. 3-5 (theta; body printed under Eq. 3-6, NOTES 1)
    eta = (values["pitching_amplitude_deg"] / math.tanh(C)
           * np.tanh(C * np.sin(w + pitch_phase_sign * values["pitching_phase_deg"] * DEG))
           + values["pitching_offset_deg"])  # Eq. 3-6 (eta; body printed under Eq. 3-5, NOTES 1)
    return phi, theta, eta
