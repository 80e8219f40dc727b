"""`python -m taichi_flap fit DATA.csv`: the 14-parameter form and a Fourier series fitted to
measured wing angles, with the fit error per angle and a case snippet.

Procedure (docs/CASES.md, "Measured kinematics"):

1. The angles of each wing, phi (stroke), theta (deviation), eta (rotation) in degrees, are read
   per time (seconds or cycles t/T); samples of several cycles fold onto one.
   Digitised positions of a span station (along the stroke plane s, normal to it d, in mm, at
   radius r) are turned into angles first (`angles_from_station_positions`).
2. A Fourier series of n harmonics per angle (n may differ per angle) is fitted by linear least
   squares to all samples: the measured wingbeat, smoothed (`fit_fourier`).
3. The thesis's 14-parameter form (Eqs. 3-4..3-6) is fitted by nonlinear least squares to that
   Fourier series on a uniform grid over the cycle (each angle separately: its amplitude,
   offset, phase and shape K, N or C_eta; N by trying 1 and 2).
4. Errors, RMS and maximum in degrees, per angle: of each form against the data points, against
   the wingbeat average (the mean of the samples at the same time of the cycle, where every
   cycle is sampled at the same phases), and of the 14-parameter form against the Fourier series.

The 14-parameter form uses pitch_phase_sign = +1 (the default option).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.kinematic_forms import (ANGLE_SYMBOLS, ANGLES, DEG, FIELD_ANGLE_TERMS,
    cos_sin_to_amplitude_phase, evaluate_fourier_phase, fit_fourier, thesis_angles_deg)

DEFAULT_GRID = 200  # uniform phases of the 14-parameter fit to the Fourier series


# ----------------------------------------------------------------------------------------------
# Digitised positions -> angles


def angles_from_station_positions(s_mm, d_mm, pitch_deg, station_radius_mm, coning_deg=0.0,
                                  stroke_coning_deg=None, pitch_offset_deg=0.0, pitch_sign=1.0):
    """phi, theta, eta (deg) from the positions of a span station seen from the side.

    s: along the stroke plane, d: normal to it, both in mm, at radius r = station_radius_mm.
    The station lies at r (cos theta cos phi, cos theta sin phi, sin theta) in the stroke-plane
    frame, so s = r cos(theta) sin(phi) and d = r sin(theta). With the mean deviation (coning)
    theta_c taken as given (the side view does not fix it: d is measured about its own mean):

        phi   = asin(s / (r cos theta_s))           theta_s = stroke_coning_deg (default theta_c)
        theta = theta_c + asin((d - mean d) / r)
        eta   = pitch_offset_deg + pitch_sign * pitch

    For Wang & Russell 2007 (the paper's pitch beta is the chord's angle from the stroke plane,
    psi_paper = 90 deg - psi): eta = 180 deg - beta, i.e. pitch_offset_deg 180, pitch_sign -1.
    """
    r = float(station_radius_mm)
    c_s = coning_deg if stroke_coning_deg is None else stroke_coning_deg
    s = np.asarray(s_mm, dtype=float)
    d = np.asarray(d_mm, dtype=float)
    ratio = s / (r * math.cos(c_s * DEG))
    if np.any(np.abs(ratio) > 1.0):
        raise ValueError(f"|s| exceeds the station radius {r:g} mm cos(coning): not a position on the stroke")
    phi = np.degrees(np.arcsin(ratio))
    theta = coning_deg + np.degrees(np.arcsin(np.clip((d - d.mean()) / r, -1.0, 1.0)))
    eta = pitch_offset_deg + pitch_sign * np.asarray(pitch_deg, dtype=float)
    return {"weaving": phi, "flapping": theta, "pitching": eta}


# ----------------------------------------------------------------------------------------------
# Least squares with bounds (small problems: a damped Gauss-Newton step, clipped to the bounds)


def _levenberg_marquardt(residual, x0, lower, upper, max_iterations=200, tol=1e-14):
    x = np.clip(np.asarray(x0, dtype=float), lower, upper)
    r = residual(x)
    cost = float(r @ r)
    lam = 1e-3
    for _ in range(max_iterations):
        h = 1e-7 * np.maximum(np.abs(x), 1.0)
        J = np.empty((r.size, x.size))
        for j in range(x.size):  # central differences, inside the bounds
            xp, xm = x.copy(), x.copy()
            xp[j] = min(x[j] + h[j], upper[j])
            xm[j] = max(x[j] - h[j], lower[j])
            J[:, j] = (residual(xp) - residual(xm)) / (xp[j] - xm[j])
        g = J.T @ r
        A = J.T @ J
        improved = False
        for _ in range(30):
            step = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
            x_new = np.clip(x + step, lower, upper)
            r_new = residual(x_new)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                improved = cost - cost_new > tol * max(cost, 1e-300)
                x, r, cost = x_new, r_new, cost_new
                lam = max(lam / 3.0, 1e-12)
                break
            lam *= 4.0
        if not improved:
            break
    return x, cost


def _first_harmonic(phase, y):
    """Mean, amplitude and delta (rad) of the first harmonic, x0 + X cos(2 pi s + delta)."""
    c = fit_fourier(phase, y, 1)
    X, delta = cos_sin_to_amplitude_phase(c[1], c[2])
    return float(c[0]), float(X), float(delta)


def _wrap_deg(x):
    return (x + 180.0) % 360.0 - 180.0


def _fit_shaped_sine(model, phase, y, shapes, lower, upper):
    """Least squares of model(amplitude, offset, phase_deg, shape) to y(phase) (Eqs. 3-4, 3-6):
    started from the first harmonic with each of `shapes` in turn (the waveform parameter K or
    C_eta), within [lower, upper]; the parameters of the start that fits best."""
    x0, X, delta = _first_harmonic(phase, y)
    lower, upper = np.array(lower), np.array(upper)
    best = None
    for shape in shapes:
        p, cost = _levenberg_marquardt(lambda p: model(p) - y, [X, x0, math.degrees(delta) + 90.0, shape],
                                       lower, upper)
        if best is None or cost < best[1]:
            best = (p, cost)
    return best[0]


def fit_weaving(phase, y):
    """Eq. 3-4 fitted to y(phase) (deg): amplitude, offset, phase, K."""
    w = 2.0 * math.pi * phase

    def model(p):
        A, off, ph, K = p
        return A / math.asin(K) * np.arcsin(K * np.sin(w + ph * DEG)) + off

    A, off, ph, K = _fit_shaped_sine(model, phase, y, (0.01, 0.5, 0.9),
                                     [0.0, -90.0, -720.0, 1e-4], [90.0, 90.0, 720.0, 0.999])
    return {"weaving_amplitude_deg": A, "weaving_offset_deg": off, "weaving_phase_deg": _wrap_deg(ph),
            "weaving_shape_K": K}


def fit_flapping(phase, y):
    """Eq. 3-5 (theta; body printed under Eq. 3-6, NOTES 1) fitted to y(phase): linear least squares for N = 1 and N = 2."""
    best = None
    for N in (1, 2):
        A = np.stack([np.ones_like(phase), np.cos(2 * math.pi * N * phase), np.sin(2 * math.pi * N * phase)], -1)
        c, *_ = np.linalg.lstsq(A, y, rcond=None)
        cost = float(np.sum((A @ c - y) ** 2))
        if best is None or cost < best[1] - 1e-12 * max(cost, 1e-300):
            best = ((N, c), cost)
    N, (off, a, b) = best[0]
    amp, ph = cos_sin_to_amplitude_phase(a, b)  # a cos + b sin = amp cos(N w + ph)
    return {"flapping_amplitude_deg": float(amp), "flapping_offset_deg": float(off),
            "flapping_phase_deg": float(math.degrees(ph)), "flapping_multiplier_N": int(N)}


def fit_pitching(phase, y):
    """Eq. 3-6 (eta; body printed under Eq. 3-5, NOTES 1) fitted to y(phase): amplitude, offset, phase, C_eta."""
    w = 2.0 * math.pi * phase

    def model(p):
        B, off, ph, C = p
        return B / math.tanh(C) * np.tanh(C * np.sin(w + ph * DEG)) + off

    B, off, ph, C = _fit_shaped_sine(model, phase, y, (0.5, 1.5, 3.0, 6.0),
                                     [0.0, -180.0, -720.0, 1e-3], [180.0, 180.0, 720.0, 50.0])
    return {"pitching_amplitude_deg": B, "pitching_offset_deg": off, "pitching_phase_deg": _wrap_deg(ph),
            "pitching_shape_C_eta": C}


_FITTERS = {"weaving": fit_weaving, "flapping": fit_flapping, "pitching": fit_pitching}


# ----------------------------------------------------------------------------------------------
# One wing


def _errors(residual):
    r = np.asarray(residual, dtype=float)
    return {"rms": float(np.sqrt(np.mean(r ** 2))), "max": float(np.max(np.abs(r)))}


def wingbeat_average(phase, values, decimals=6):
    """(phases, mean of the samples at each phase) when every phase occurs equally often
    (each cycle sampled at the same times of the cycle), else None."""
    key = np.round(np.mod(phase, 1.0), decimals)
    uniq, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    if len(uniq) == len(key) or np.any(counts != counts[0]):
        return None
    return uniq, np.bincount(inverse, weights=values) / counts


@dataclass
class WingFit:
    """The fits of one wing: parameters (case units), Fourier coefficients (deg) and errors (deg)."""
    name: str
    parameters_14: dict  # case key -> value (without frequency and stroke plane)
    fourier: dict  # angle -> [x0, a1, b1, ...] (deg)
    errors: dict = field(default_factory=dict)  # form -> reference -> angle -> {"rms", "max"}

    def fourier_amplitude_phase(self, angle):
        c = np.asarray(self.fourier[angle])
        X, delta = cos_sin_to_amplitude_phase(c[1::2], c[2::2])
        return float(c[0]), [float(x) for x in X], [float(math.degrees(d)) for d in delta]


def fit_wing(name, phase, angles, harmonics, grid=DEFAULT_GRID) -> WingFit:
    """Both forms fitted to one wing's angles (deg) sampled at `phase` = t/T (several cycles fold).

    harmonics: an int, or {angle: int} (angles: weaving, flapping, pitching)."""
    phase = np.asarray(phase, dtype=float)
    if isinstance(harmonics, int):
        harmonics = {a: harmonics for a in ANGLES}
    fourier = {a: fit_fourier(phase, angles[a], harmonics[a]) for a in ANGLES}
    s_grid = np.arange(grid) / grid
    params = {}
    for a in ANGLES:
        params.update(_FITTERS[a](s_grid, evaluate_fourier_phase(fourier[a], s_grid)))
    fit = WingFit(name, params, {a: [float(x) for x in fourier[a]] for a in ANGLES})

    def thesis(s):
        return dict(zip(ANGLES, thesis_angles_deg(params, s)))

    at_data = thesis(phase)
    at_grid = thesis(s_grid)
    errors = {"parameters_14": {"data": {}, "wingbeat_average": {}, "fourier": {}},
              "fourier": {"data": {}, "wingbeat_average": {}}}
    for a in ANGLES:
        y = np.asarray(angles[a], dtype=float)
        errors["parameters_14"]["data"][a] = _errors(at_data[a] - y)
        errors["fourier"]["data"][a] = _errors(evaluate_fourier_phase(fourier[a], phase) - y)
        errors["parameters_14"]["fourier"][a] = _errors(at_grid[a] - evaluate_fourier_phase(fourier[a], s_grid))
        avg = wingbeat_average(phase, y)
        if avg is not None:
            s_avg, y_avg = avg
            errors["parameters_14"]["wingbeat_average"][a] = _errors(thesis(s_avg)[a] - y_avg)
            errors["fourier"]["wingbeat_average"][a] = _errors(evaluate_fourier_phase(fourier[a], s_avg) - y_avg)
    for form in errors.values():
        if not form["wingbeat_average"]:
            del form["wingbeat_average"]
    fit.errors = errors
    return fit


# ----------------------------------------------------------------------------------------------
# Output


def error_table(fits) -> str:
    """The fit errors (deg) as a plain-text table, one row per wing, form and reference."""
    head = f"{'wing':<10} {'form':<14} {'against':<17}" + "".join(
        f" {f'{t} {s} RMS':>18} {'max':>6}" for t, s in zip(FIELD_ANGLE_TERMS, ANGLE_SYMBOLS))
    lines = [head]
    for fit in fits:
        for form, refs in fit.errors.items():
            for ref, per_angle in refs.items():
                cells = "".join(f" {per_angle[a]['rms']:>18.3f} {per_angle[a]['max']:>6.2f}" for a in ANGLES)
                lines.append(f"{fit.name:<10} {form:<14} {ref:<17}{cells}")
    return "\n".join(lines)


def _yaml_list(xs):
    return "[" + ", ".join(f"{x:.6g}" for x in xs) + "]"


def case_snippet(fits, frequency_hz, stroke_plane_deg) -> str:
    """The `kinematics:` block of a case, both forms (the Fourier one active, the 14-parameter
    one commented out beside it). stroke_plane_deg: {wing name: beta in deg}."""
    lines = ["kinematics:"]
    for fit in fits:
        lines.append(f"  {fit.name}:")
        lines.append("    form: fourier               # x = mean + sum_k amplitude_k cos(2 pi k f t + phase_k)")
        lines.append(f"    frequency_hz: {frequency_hz:.6g}")
        lines.append(f"    stroke_plane_angle_deg: {stroke_plane_deg[fit.name]:.6g}")
        for a, term in zip(ANGLES, FIELD_ANGLE_TERMS):
            mean, X, delta = fit.fourier_amplitude_phase(a)
            lines.append(f"    {a}_angle_deg:        # {term} angle")
            lines.append(f"      mean: {mean:.6g}")
            lines.append(f"      amplitude: {_yaml_list(X)}")
            lines.append(f"      phase: {_yaml_list(delta)}")
    lines.append("# the thesis's 14-parameter form fitted to the same motion:")
    lines.append("# kinematics:")
    for fit in fits:
        lines.append(f"#   {fit.name}:")
        lines.append(f"#     frequency_hz: {frequency_hz:.6g}")
        lines.append(f"#     stroke_plane_angle_deg: {stroke_plane_deg[fit.name]:.6g}")
        for k, v in fit.parameters_14.items():
            lines.append(f"#     {k}: {v if isinstance(v, int) else f'{v:.6g}'}")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------------
# Command line (`python -m taichi_flap fit`)

WING_SUFFIXES = {"": "wing", "_fore": "forewing", "_forewing": "forewing", "_hind": "hindwing",
                 "_hindwing": "hindwing"}
_ANGLE_NAMES = {a: (f"{a}_deg", f"{a}_angle_deg", f"{fld}_deg", f"{fld}_angle_deg", f"{sym}_deg")
                for a, fld, sym in zip(ANGLES, FIELD_ANGLE_TERMS, ANGLE_SYMBOLS)}
_ANGLE_ALIASES = {name: a for a, fld, sym in zip(ANGLES, FIELD_ANGLE_TERMS, ANGLE_SYMBOLS) for name in (a, fld, sym)}
TIME_COLUMNS = ("t", "t_s", "time_s", "t_over_T")

EXAMPLES = """\
examples:
  python -m taichi_flap fit angles.csv --frequency-hz 26.3 --harmonics 3
      angles.csv: t (s) and weaving_deg, flapping_deg, pitching_deg (or stroke_deg,
      deviation_deg, rotation_deg; or phi_deg, theta_deg, eta_deg), optionally with the
      suffixes _fore and _hind for two wing pairs
  python -m taichi_flap fit kinematics.csv --time-unit cycles --frequency-hz 33.4 \\
      --station-positions --span-mm 46,43 --coning-deg 10,-5 --pitch-offset-deg 180 \\
      --pitch-sign -1 --stroke-plane-deg 53,44 --harmonics weaving=2,flapping=5,pitching=4
      Wang & Russell 2007 (../shared/validation/wang_russell_2007/): s_mm, d_mm at 2/3 span
      and the paper's pitch beta_deg (eta = 180 deg - beta)
"""


MAX_DATA_BYTES = 20_000_000  # a measured CSV of a few cycles is kilobytes; checked before reading
MAX_ROWS = 200_000
MAX_GRID = 100_000  # --grid: phases per cycle (the default 200 resolves any four-harmonic motion)


def _read_columns(path):
    """{column: samples} of a CSV, strictly: a regular file under MAX_DATA_BYTES (size checked before
    reading), UTF-8 (a leading BOM dropped), one header of distinct names, every row as long as the
    header, every cell a finite number; else a ValueError naming the file (and line and column)."""
    import csv
    import os
    import stat

    try:
        st = os.stat(path)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the data ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path}: not a regular file (a device, pipe or folder); give a CSV file")
    if st.st_size > MAX_DATA_BYTES:
        raise ValueError(f"{path}: {st.st_size} bytes, more than a measured CSV needs (limit {MAX_DATA_BYTES})")
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = [(i, r) for i, r in enumerate(csv.reader(fh), 1) if r and not r[0].lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: not a readable UTF-8 CSV file ({str(exc)[:120]})") from None
    if len(rows) < 2:
        raise ValueError(f"{path}: needs a header line and at least one row of samples")
    if len(rows) - 1 > MAX_ROWS:
        raise ValueError(f"{path}: {len(rows) - 1} rows, more than {MAX_ROWS}")
    header = [h.strip() for h in rows[0][1]]
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:
        raise ValueError(f"{path}: column {', '.join(twice)} given twice in the header")
    data = np.empty((len(rows) - 1, len(header)))
    for k, (line, r) in enumerate(rows[1:]):
        if len(r) != len(header):
            raise ValueError(f"{path}: line {line} has {len(r)} cells, the header {len(header)}")
        for j, cell in enumerate(r):
            try:
                data[k, j] = float(cell)
            except ValueError:
                raise ValueError(f"{path}: line {line}, column {header[j]}: not a number: {cell.strip()[:40]!r}") from None
            if not np.isfinite(data[k, j]):
                raise ValueError(f"{path}: line {line}, column {header[j]}: {cell.strip()} is not a finite number "
                                 "(drop the row, or fill the sample)")
    return {h: data[:, j].copy() for j, h in enumerate(header)}


def _harmonics(text):
    """'4' -> 4; 'weaving=2,flapping=5,pitching=4' (or stroke/deviation/rotation, phi/theta/eta)."""
    def count(n):
        try:
            k = int(n)
        except ValueError:
            raise ValueError(f"--harmonics: {n.strip()!r} is not a whole number of harmonics") from None
        if not 1 <= k <= 1000:
            raise ValueError(f"--harmonics: {k} harmonics; give 1 to 1000")
        return k

    if "=" not in text:
        return count(text)
    out = {}
    for item in text.split(","):
        name, _, n = item.partition("=")
        if name.strip() not in _ANGLE_ALIASES:
            raise ValueError(f"--harmonics: unknown angle {name.strip()!r} (use {', '.join(ANGLES)})")
        out[_ANGLE_ALIASES[name.strip()]] = count(n)
    missing = [a for a in ANGLES if a not in out]
    if missing:
        raise ValueError(f"--harmonics: no number for {', '.join(missing)}")
    return out


def _per_wing(text, n, what):
    try:
        vals = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ValueError(f"{what}: {str(text)[:40]!r} is not a number (or one per wing, comma-separated)") from None
    if not all(np.isfinite(vals)):
        raise ValueError(f"{what}: {text} is not finite")
    if len(vals) == 1:
        vals = vals * n
    if len(vals) != n:
        raise ValueError(f"{what}: give one value or one per wing ({n})")
    return vals


def wings_from_columns(columns, station_positions=False, span_mm=None, station_fraction=2.0 / 3.0,
                       coning_deg="0", stroke_coning_deg=None, pitch_offset_deg=0.0, pitch_sign=1.0):
    """{wing name: {angle: degrees}} from the CSV's columns (see EXAMPLES)."""
    wings = {}
    for sfx, name in WING_SUFFIXES.items():
        if station_positions:
            pitch = [c for c in (f"beta_deg{sfx}", f"pitch_deg{sfx}") if c in columns]
            if f"s_mm{sfx}" in columns and f"d_mm{sfx}" in columns and pitch:
                wings[name] = (columns[f"s_mm{sfx}"], columns[f"d_mm{sfx}"], columns[pitch[0]])
        else:
            found = {a: [n + sfx for n in names if n + sfx in columns] for a, names in _ANGLE_NAMES.items()}
            if all(len(v) == 1 for v in found.values()):
                wings[name] = {a: columns[v[0]] for a, v in found.items()}
    if not wings:
        want = "s_mm, d_mm and beta_deg (or pitch_deg)" if station_positions else \
            "one column per angle: " + "; ".join(" or ".join(v[:3]) for v in _ANGLE_NAMES.values())
        raise ValueError(f"no wing found in the columns {', '.join(columns)}: need {want} "
                         f"(suffixes {', '.join(s for s in WING_SUFFIXES if s)} for two pairs)")
    if station_positions:
        if span_mm is None:
            raise ValueError("--station-positions needs --span-mm (the wing length of each wing)")
        n = len(wings)
        spans = _per_wing(span_mm, n, "--span-mm")
        if not all(v > 0 for v in spans):
            raise ValueError(f"--span-mm: {span_mm}: a wing length must be > 0 mm")
        cones = _per_wing(coning_deg, n, "--coning-deg")
        scones = cones if stroke_coning_deg is None else _per_wing(stroke_coning_deg, n, "--stroke-coning-deg")
        wings = {name: angles_from_station_positions(s, d, p, station_fraction * spans[i], cones[i], scones[i],
                                                     pitch_offset_deg, pitch_sign)
                 for i, (name, (s, d, p)) in enumerate(wings.items())}
    return wings


def add_arguments(ap):
    ap.add_argument("data", help="CSV of measured angles (or span-station positions) over one or more cycles")
    ap.add_argument("--frequency-hz", type=float, required=True, help="wingbeat frequency f (Hz)")
    ap.add_argument("--time-unit", choices=("s", "cycles"), default=None,
                    help="unit of the time column 't' (default: s; a column 't_over_T' is in cycles)")
    ap.add_argument("--harmonics", default="4",
                    help="harmonics of the Fourier series: one number, or per angle 'weaving=2,flapping=5,pitching=4' "
                         "(default 4)")
    ap.add_argument("--grid", type=int, default=DEFAULT_GRID,
                    help=f"phases per cycle on which the 14-parameter form is fitted to the Fourier series "
                         f"(default {DEFAULT_GRID})")
    ap.add_argument("--stroke-plane-deg", default="0",
                    help="stroke-plane angle beta of each wing for the snippet (deg; one value or one per wing)")
    ap.add_argument("--station-positions", action="store_true",
                    help="the columns are positions of a span station: s_mm (along the stroke plane), d_mm "
                         "(normal to it) and a pitch beta_deg or pitch_deg")
    ap.add_argument("--span-mm", help="wing length R of each wing (mm), with --station-positions")
    ap.add_argument("--station-fraction", type=float, default=2.0 / 3.0,
                    help="station radius / R (default 2/3)")
    ap.add_argument("--coning-deg", default="0",
                    help="mean deviation (coning) angle of each wing; d is taken about its mean (default 0)")
    ap.add_argument("--stroke-coning-deg", default=None,
                    help="coning used to unproject s (default: --coning-deg)")
    ap.add_argument("--pitch-offset-deg", type=float, default=0.0,
                    help="rotation angle eta = offset + sign * pitch column (default 0)")
    ap.add_argument("--pitch-sign", type=float, choices=(1.0, -1.0), default=1.0, help="see --pitch-offset-deg")
    ap.add_argument("--out", help="case snippet to write (default: <DATA>_kinematics.yaml in the current folder)")
    ap.add_argument("--json", help="also write the fits and errors to this JSON file")


def run(args) -> int:
    from pathlib import Path

    if not (np.isfinite(args.frequency_hz) and args.frequency_hz > 0):
        raise ValueError(f"--frequency-hz: {args.frequency_hz:g}: the wingbeat frequency must be a finite number > 0 Hz")
    if not 3 <= args.grid <= MAX_GRID:
        raise ValueError(f"--grid: {args.grid}: give 3 to {MAX_GRID} phases per cycle")
    out = Path(args.out or f"{Path(args.data).stem}_kinematics.yaml")
    _check_snippet_path(out, args.data)  # before any work: never the data itself, never another file
    if args.json:
        from ..runs.folder import check_output_file

        check_output_file(args.json)
    columns = _read_columns(args.data)
    tcol = [c for c in TIME_COLUMNS if c in columns]
    if len(tcol) != 1:
        raise ValueError(f"{args.data}: need one time column ({', '.join(TIME_COLUMNS)}); columns: {', '.join(columns)}")
    unit = args.time_unit or ("cycles" if tcol[0] == "t_over_T" else "s")
    t = columns.pop(tcol[0])
    phase = t if unit == "cycles" else t * args.frequency_hz
    if not np.ptp(phase) > 0:
        raise ValueError(f"{args.data}: every sample is at the same time ({t[0]:g}); a fit needs samples over the cycle")
    wings = wings_from_columns(columns, args.station_positions, args.span_mm, args.station_fraction,
                               args.coning_deg, args.stroke_coning_deg, args.pitch_offset_deg, args.pitch_sign)
    harmonics = _harmonics(args.harmonics)
    fits = [fit_wing(name, phase, angles, harmonics, args.grid) for name, angles in wings.items()]
    betas = dict(zip(wings, _per_wing(args.stroke_plane_deg, len(wings), "--stroke-plane-deg")))
    print(f"fit of {args.data}: {len(phase)} samples, t/T from {phase.min():.4g} to {phase.max():.4g}, "
          f"f = {args.frequency_hz:g} Hz, "
          f"Fourier harmonics {harmonics}")
    print("errors in degrees (RMS and max); 'fourier' under 'against' is the fitted Fourier series, "
          "'wingbeat_average' the mean of the samples at each time of the cycle")
    print(error_table(fits))
    snippet = case_snippet(fits, args.frequency_hz, betas)
    if len(fits) == 1:  # one pair: the kinematics block takes the keys directly
        snippet = snippet.replace("#   wing:\n", "").replace("  wing:\n", "").replace("\n    ", "\n  ")
        snippet = snippet.replace("#     ", "#   ")
    from ..runs.files import atomic_write_bytes

    atomic_write_bytes(out, snippet.encode())
    print(f"wrote {out}")
    if args.json:
        from ..runs.files import write_json

        write_json(args.json, {f.name: {"parameters_14": f.parameters_14, "fourier_cos_sin_deg": f.fourier,
                                        "errors_deg": f.errors} for f in fits})
        print(f"wrote {args.json}")
    return 0


SNIPPET_HEAD = "kinematics:\n"  # what every snippet of case_snippet starts with


def _check_snippet_path(out, data):
    """The snippet's path may be a new file or a snippet fit wrote before; never the data (nor any
    other existing file): refused with one line before the fit starts."""
    import os

    if out.exists() or out.is_symlink():
        try:
            same = os.path.samefile(out, data)
        except OSError:
            same = False
        if same:
            raise ValueError(f"{out}: is the data file itself; give another --out")
        if not out.is_file() or out.is_symlink():
            raise ValueError(f"{out}: exists and is not a regular file; give another --out")
        with open(out, "rb") as fh:
            head = fh.read(len(SNIPPET_HEAD))
        if head != SNIPPET_HEAD.encode():
            raise ValueError(f"{out}: exists and is not a snippet fit wrote; refusing to overwrite it: give another --out")


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m taichi_flap fit", description=__doc__.split("\n\n")[0],
                                 epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(ap)
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
