"""Our numbers beside independent data (`python -m taichi_flap validate --independent`).

Every comparison of docs/VALIDATION.md "Against independent data" is declared once here: what is
compared, the datum and its source (paper, table or figure; ../shared/validation/README.md), how
ours is computed (a bundled case or the model's steady coefficients, always with the **package
defaults**: the case's `model:` section removed), the target and why, and how the status follows
from the error. The command prints the table; `--write docs/VALIDATION.md` regenerates the marked
block of the docs from the same rows, so that the numbers the docs quote are the command's.

Grid: the cases' own 100 x 1000 (span elements x time steps), float64, Taichi engine; `--quick`
20 x 200. The power-curve rows need optimisations (a reduced protocol, `POWER_CURVE_PROTOCOL`, about
a minute and a half per speed) and run only with `--optimise`.
"""
from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from .. import model
from ..case.load import case_from_mapping, read_yaml
from ..cases import case_path
from ..model.options import DICKINSON_1999_LIFT
from . import robofly

# -- the data (each with its source; ../shared/validation/README.md) -------------------------------
WANG_RUSSELL_CFD_LIFT = 0.811  # Wang & Russell 2007: mean of force.csv (5 cycles, trapezoid), weights of 620 mg
SUN_DU_CFD = {"lift_to_weight": 1.00, "mean_lift_coefficient": 1.50, "power_W_per_kg": 46.0}  # thesis Table 3-6
WILLMOTT_ELLINGTON_POWER = {0.0: 55.34, 3.0: 35.68, 4.0: 30.57, 5.0: 41.33}  # W/kg, thesis Table 4-2
ROBOFLY_DRAG_ANGLES_DEG = (20.0, 30.0, 40.0)

WANG_RUSSELL_SOURCE = "Wang & Russell 2007, CFD: the mean of force.csv"
SUN_DU_SOURCE = "Sun & Du 2003 CFD, as quoted in thesis Table 3-6"
ROBOFLY_SOURCE = "Dickinson, Lehmann & Sane 1999 (Science 284:1954, Fig. 3 fit)"
WILLMOTT_SOURCE = "Willmott & Ellington 1997, thesis Table 4-2"

# -- the cases, with the package defaults ---------------------------------------------------------
WANG_RUSSELL_MEASURED = "wang_russell_2007_measured.yaml"
WANG_RUSSELL_FIT = "wang_russell_2007_14_parameters.yaml"
SUN_DU = "hawkmoth_hover_sun_du.yaml"
TABLE_4_1_HOVER = "hawkmoth_table_4_1_V0.yaml"
POWER_CURVE_CASE = "hawkmoth_level_sweep.yaml"
# the reduced search protocol of the power-curve optima (docs/VALIDATION.md: not the thesis's 10 per
# parameter, 1000 iterations, 40 x 400): 6 particles per free parameter, at most 150 iterations, a
# 20 x 200 search grid, seed 1, the local polish on (the package default); the optimum re-evaluated
# on the case's 100 x 1000
POWER_CURVE_PROTOCOL = {"particles_per_dimension": 6, "max_iterations": 150, "seed": 1,
                        "search_resolution": {"span_elements": 20, "time_steps": 200}}

QUICK = model.Resolution(span_elements=20, time_steps=200)

# -- statuses -------------------------------------------------------------------------------------
PASS, GOAL_MISSED, TARGET_MISSED, REPORTED, NOT_RUN = "pass", "goal missed", "target missed", "reported", "not run"


@dataclass(frozen=True)
class Target:
    """What a comparison asks. kind: "within" (|error| <= percent, a stricter goal optional),
    "bracket" (the datum between our lowest and highest value), "at_least" (every value >= bound)
    or "reported" (no target: shown beside the datum only)."""

    kind: str
    percent: float | None = None
    goal: float | None = None
    bound: float | None = None

    def text(self) -> str:
        if self.kind == "within":
            return f"within {self.percent:g} %" + (f" (goal {self.goal:g} %)" if self.goal is not None else "")
        if self.kind == "bracket":
            return "datum between our storage limits"
        if self.kind == "at_least":
            return f"every k >= {self.bound:g}"
        return "none (reported)"


@dataclass(frozen=True)
class Measured:
    """Ours: the values the target reads, their shown text, and details (parts, k) for the reader."""

    values: tuple
    shown: str
    detail: str = ""


@dataclass(frozen=True)
class Comparison:
    key: str
    label: str  # the first cell of the docs' row: unique, it names the row when the block is rewritten
    datum: float | None  # None where the datum is a bound (shown in datum_text)
    datum_text: str
    source: str
    how: str  # how ours is computed
    target: Target
    reason: str  # why this target
    compute: Callable = field(repr=False, compare=False)
    optimisation: bool = False  # needs optimisations: run only with --optimise
    gap: str = ""  # where a target is missed: what the docs attribute the gap to (and where)


def error_percent(ours: float, datum: float) -> float:
    return (ours / datum - 1.0) * 100.0


def status_of(target: Target, values, datum) -> tuple:
    """(status, note): pass, goal missed (within the tolerance, not the goal) or target missed, with by
    how many percentage points; reported where there is no target."""
    if target.kind == "reported":
        return REPORTED, ""
    if target.kind == "at_least":
        low = min(values)
        return (PASS, "") if low >= target.bound else (TARGET_MISSED, f"lowest {low:.3g}")
    if target.kind == "bracket":
        lo, hi = min(values), max(values)
        return (PASS, "") if lo <= datum <= hi else (TARGET_MISSED, f"{datum:g} outside [{lo:.3g}, {hi:.3g}]")
    err = abs(error_percent(values[0], datum))
    if err > target.percent:
        return TARGET_MISSED, f"|error| {err:.1f} % > {target.percent:g} %"
    if target.goal is not None and err > target.goal:
        return GOAL_MISSED, f"|error| {err:.1f} % > goal {target.goal:g} %"
    return PASS, ""


# -- computing ours ------------------------------------------------------------------------------
class Context:
    """The engine, the grid and a cache, so that a case evaluated for one row serves the others."""

    def __init__(self, engine, resolution=None, stream=None):
        self.engine, self.resolution, self.stream = engine, resolution, stream
        self._results = {}
        self._optima = None

    def defaults_case(self, name, changes=None, drop=()):
        """A bundled case with the package defaults: its `model:` section removed (and the `drop` keys);
        `changes` replace top-level sections."""
        path = case_path(name)
        data = read_yaml(path)
        for key in ("model", *drop):
            data.pop(key, None)
        for key, value in (changes or {}).items():
            data[key] = value
        case = case_from_mapping(path, data)
        if self.resolution is not None:
            case = replace(case, resolution=self.resolution)
        return case

    def evaluate(self, name) -> dict:
        """Engine cycle means of a bundled case with the package defaults (its own induced flow)."""
        if name not in self._results:
            case = self.defaults_case(name)
            self._results[name] = self.engine.evaluate(case.parameters[None, :], case.insect, case.flight,
                                                       case.options, case.resolution,
                                                       layouts=case.layouts or None)
        return self._results[name]

    def power_curve_optima(self) -> dict:
        """{speed: summary of the optimum} for the Willmott & Ellington speeds (POWER_CURVE_PROTOCOL)."""
        if self._optima is None:
            from ..drivers.optimisation import run_optimisation

            self._optima = {}
            for speed in WILLMOTT_ELLINGTON_POWER:
                data = read_yaml(case_path(POWER_CURVE_CASE))
                optimise = {**data["optimise"], **POWER_CURVE_PROTOCOL}
                optimise.pop("checkpoint_every", None)
                changes = {"flight": {**data["flight"], "speed_m_s": speed}, "optimise": optimise}
                case = self.defaults_case(POWER_CURVE_CASE, changes, drop=("sweep",))
                with tempfile.TemporaryDirectory(prefix="independent_") as out:
                    self._optima[speed] = run_optimisation(case, Path(out) / "run", self.engine,
                                                           stream=self.stream, figures=False)
        return self._optima


def _pairs(out) -> str:
    fore, hind = out["lift_to_weight_by_pair"][0]
    return f"fore {fore:.3f} + hind {hind:.3f}"


def _k(out) -> float:
    return float(out["induced_power_factor"][0])


def _wang_russell(name):
    def compute(ctx):
        out = ctx.evaluate(name)
        lw = float(out["lift_to_weight"][0])
        return Measured((lw,), f"{lw:.3f}", f"{_pairs(out)}; k {_k(out):.2f}; T/W {out['thrust_to_weight'][0]:.2f}")
    return compute


def _sun_du(key, digits=3):
    def compute(ctx):
        out = ctx.evaluate(SUN_DU)
        value = float(out[key][0])
        return Measured((value,), f"{value:.{digits}f}", f"k {_k(out):.2f}")
    return compute


def _sun_du_power(ctx):
    out = ctx.evaluate(SUN_DU)
    none, perfect = (float(out[k][0]) for k in ("power_total_zero_storage_per_kg", "power_total_perfect_storage_per_kg"))
    return Measured((none, perfect), f"{none:.1f} / {perfect:.1f}",
                    f"no / perfect elastic storage; aero {out['power_aero_per_kg'][0]:.1f}, "
                    f"inertial {out['power_inertial_per_kg'][0]:.1f}")


HOVER_CASES = (("Sun & Du", SUN_DU), ("Wang & Russell measured", WANG_RUSSELL_MEASURED),
               ("Wang & Russell fit", WANG_RUSSELL_FIT), ("Table 4-1 V0", TABLE_4_1_HOVER))


def _hover_k(ctx):
    ks = [(label, _k(ctx.evaluate(name))) for label, name in HOVER_CASES]
    low = min(k for _, k in ks)
    return Measured(tuple(k for _, k in ks), f"min {low:.2f}", "; ".join(f"{label} {k:.2f}" for label, k in ks))


ALPHA_GRID_DEG = np.linspace(0.0, 90.0, 9001)  # 0.01 deg steps for the maximum of C_L(alpha)


def default_section(wing):
    """alpha (rad) -> C_L, C_D of the package's default coefficient model on `wing`, with the slope the
    default momentum inflow pairs it with (Eq. M-0 where the model is the thesis form)."""
    from ..engine.reference import force_coefficients

    options = model.ModelOptions()
    C_t = model.translational_coefficient(wing, options.induced_flow)
    return lambda alpha: force_coefficients(alpha, C_t, wing, options)


def dickinson_lift(alpha_deg):
    return robofly.dickinson_lift(alpha_deg)


def dickinson_drag(alpha_deg):
    return robofly.dickinson_drag(alpha_deg)


def _robofly_lift_max(ctx):
    wing = robofly.robofly_wing()
    lift, _, _ = robofly.revolving_wing(default_section(wing), ALPHA_GRID_DEG, wing)
    i = int(np.argmax(lift))
    return Measured((float(lift[i]),), f"{lift[i]:.3f}", f"at {ALPHA_GRID_DEG[i]:.1f} deg")


def _robofly_drag(alpha):
    def compute(ctx):
        wing = robofly.robofly_wing()
        _, drag, _ = robofly.revolving_wing(default_section(wing), [alpha], wing)
        return Measured((float(drag[0]),), f"{drag[0]:.3f}")
    return compute


def _power_curve(speed):
    def compute(ctx):
        s = ctx.power_curve_optima()[speed]
        p = s["power_to_weight_W_per_kg"]
        k = s["induced_power"]["factor_k"]
        return Measured((p["total"],), f"{p['total']:.1f}",
                        f"aero {p['aero']:.1f}, inertial {p['inertial']:.1f}; L/W {s['lift_to_weight']:.3f}, "
                        f"T/W {s['thrust_to_weight']:.4f}; k " + ("undefined" if k is None else f"{k:.2f}"))
    return compute


def _power_curve_k(ctx):
    optima = ctx.power_curve_optima()
    ks = [(speed, optima[speed]["induced_power"]["factor_k"]) for speed in optima]
    values = tuple(k if k is not None else -math.inf for _, k in ks)
    return Measured(values, f"min {min(values):.2f}",
                    "; ".join(f"{speed:g} m/s {k:.2f}" if k is not None else f"{speed:g} m/s undefined" for speed, k in ks))


WITHIN_20_GOAL_10 = Target("within", percent=20.0, goal=10.0)
WITHIN_10 = Target("within", percent=10.0)
ISSUE_20 = "issue 20's done-when"
SUN_DU_HOW = (f"`{SUN_DU}` (Sun & Du's kinematics; K, the rotation phase and C_eta = 4.5 assumed, C_eta fitted "
              "to the thesis's P/W, not to the CFD)")
K_REASON = ("momentum theory's lower bound: P_aero >= the ideal induced power of the case's disc (Eq. M-7; "
            "Nabawy & Crowther 2014: k >= 1, about 1.07 for real wing shapes)")
POWER_CURVE_HOW = (f"the optimum of `{POWER_CURVE_CASE}` at that speed (minimum P/W, trimmed level flight), "
                   "reduced protocol: 6 particles per free parameter, at most 150 iterations, 20 x 200 search "
                   "grid, seed 1, local polish on; re-evaluated on 100 x 1000; P/W total (aero + inertial)")
POWER_CURVE_REASON = ("a reduced-protocol optimum is an upper bound on the model's minimum (4 seeds at this "
                      "protocol: every optimum certified, all four seeds at one optimum at 0-3 m/s, one seed 0.33 % "
                      "and 1.88 % above the best at 4 and 5 m/s; docs/VALIDATION.md's 4-seed table); Willmott & "
                      "Ellington's is another quasi-steady model (constant induced velocity), not a measurement")

WANG_RUSSELL_GAP = ("the 620 mg mass is an allometric estimate and the datum is 2-D CFD at 2/3 span extended by "
                    "blade elements; every coefficient pairing's error: docs/MODEL.md section 8b")
SUN_DU_GAP = ("the two data imply different normalisations: with this case's wing and U_ref (2 Phi n r_2, r_2 = 0.5 R of "
              "the tear-drop) our C_L is 1.68 x our L/W, Sun & Du's 1.50 x theirs, and the thesis's own column of "
              "Table 3-6 (the same insect and kinematics) 1.52 x (1.57 / 1.03): its unprinted normalisation (NOTES 17) "
              "is 10 % from ours (as if r_2 = 0.524 R), so no pairing meets both at 10 % unless L/W is 0.90..0.98; in "
              "Sun & Du's normalisation our C_L error is the L/W error, in the thesis's +10.6 % "
              "(docs/MODEL.md section 8b)")
ROBOFLY_GAP = "the robofly is the datum the default's section coefficients were de-induced from (docs/MODEL.md 8b)"

COMPARISONS = (
    Comparison("wang_russell_measured", "Wang & Russell dragonfly hover: mean vertical force / W, measured kinematics",
               WANG_RUSSELL_CFD_LIFT, f"{WANG_RUSSELL_CFD_LIFT:.3f}", WANG_RUSSELL_SOURCE,
               f"`{WANG_RUSSELL_MEASURED}` (4-harmonic Fourier series of the digitised wingbeat average), "
               "library insect `wang_russell_dragonfly`; the datum is the paper's 2-D CFD at 2/3 span extended "
               "by blade elements, in weights of the peer's allometric 620 mg",
               WITHIN_20_GOAL_10, f"{ISSUE_20}; the mass (620 mg) is an estimate and scales every L/W",
               _wang_russell(WANG_RUSSELL_MEASURED), gap=WANG_RUSSELL_GAP),
    Comparison("wang_russell_fit", "Wang & Russell: the same, 14-parameter fit of the motion",
               WANG_RUSSELL_CFD_LIFT, f"{WANG_RUSSELL_CFD_LIFT:.3f}", WANG_RUSSELL_SOURCE,
               f"`{WANG_RUSSELL_FIT}` (../shared/validation/wang_russell_2007/fit_14_parameters.json)",
               Target("reported"), "the 14-parameter form cannot follow the hindwing's second rotation "
               "harmonic (RMS 9.9 deg), so the measured-kinematics row is the comparison",
               _wang_russell(WANG_RUSSELL_FIT)),
    Comparison("sun_du_lift", "Sun & Du hawk-moth hover: L/W", SUN_DU_CFD["lift_to_weight"],
               f"{SUN_DU_CFD['lift_to_weight']:.2f}", SUN_DU_SOURCE, SUN_DU_HOW, WITHIN_10, ISSUE_20,
               _sun_du("lift_to_weight"), gap=SUN_DU_GAP),
    Comparison("sun_du_lift_coefficient", "Sun & Du hawk-moth hover: mean C_L", SUN_DU_CFD["mean_lift_coefficient"],
               f"{SUN_DU_CFD['mean_lift_coefficient']:.2f}", SUN_DU_SOURCE,
               SUN_DU_HOW + "; C_L with U_ref = 2 Phi n r_2 and the mean chord, as Sun & Du", WITHIN_10, ISSUE_20,
               _sun_du("mean_lift_coefficient"), gap=SUN_DU_GAP),
    Comparison("sun_du_power", "Sun & Du hawk-moth hover: P/W (W/kg)", SUN_DU_CFD["power_W_per_kg"],
               f"{SUN_DU_CFD['power_W_per_kg']:.1f}", SUN_DU_SOURCE + " (elastic storage not stated)",
               SUN_DU_HOW + "; total P/W with no and with perfect elastic storage (docs/MODEL.md section 10)",
               Target("bracket"), "the source does not say which storage limit its power is, so it can only "
               "lie between ours", _sun_du_power),
    Comparison("hover_k", "Induced-power factor k of the hover cases", None, ">= 1 (actuator disc)",
               "momentum theory; Nabawy & Crowther 2014 (J. R. Soc. Interface 11:20131196)",
               "k = P_aero / P_ideal of " + ", ".join(f"`{name}`" for _, name in HOVER_CASES),
               Target("at_least", bound=1.0), K_REASON, _hover_k),
    Comparison("robofly_lift_max", "Robofly steady C_L,max", float(dickinson_lift((90.0 - DICKINSON_1999_LIFT[3])
                                                                                 / DICKINSON_1999_LIFT[2])),
               f"{float(dickinson_lift((90.0 - DICKINSON_1999_LIFT[3]) / DICKINSON_1999_LIFT[2])):.3f} at "
               f"{(90.0 - DICKINSON_1999_LIFT[3]) / DICKINSON_1999_LIFT[2]:.1f} deg", ROBOFLY_SOURCE,
               "the robofly's revolving wing (two wings, fixed alpha, constant rate) SIMULATED with the package "
               "defaults, the momentum inflow included (taichi_flap/tools/robofly.py; planform assumed: the "
               "library fruit fly's tear drop, R / c_bar = 2.90), its vertical force on the second moment of "
               "area as the robofly's; maximum over 0..90 deg in 0.01 deg steps",
               Target("within", percent=5.0), ISSUE_20 + "; the default's section coefficients were fitted to "
               "this datum (de-induced), so it checks the fit, not a prediction", _robofly_lift_max,
               gap=ROBOFLY_GAP),
    *(Comparison(f"robofly_drag_{a:g}", f"Robofly steady C_D at {a:g} deg", float(dickinson_drag(a)),
                 f"{float(dickinson_drag(a)):.3f}", ROBOFLY_SOURCE,
                 "the simulated revolving robofly wing as above: its horizontal force (section drag and the "
                 "inflow's tilt of the lift) on the second moment of area",
                 Target("reported"), "the default's section drag was de-induced from these data with the lift, "
                 "so it checks the fit", _robofly_drag(a)) for a in ROBOFLY_DRAG_ANGLES_DEG),
    *(Comparison(f"power_curve_{v:g}", f"Hawk-moth level flight P/W at {v:g} m/s (W/kg)", p, f"{p:.1f}",
                 WILLMOTT_SOURCE, POWER_CURVE_HOW, Target("reported"), POWER_CURVE_REASON, _power_curve(v),
                 optimisation=True) for v, p in WILLMOTT_ELLINGTON_POWER.items()),
    Comparison("power_curve_k", "Induced-power factor k of the power-curve optima", None,
               ">= 1 (actuator disc, Glauert at the speed)", "momentum theory (Eq. M-7 at the case's speed)",
               "k of each optimum above, against the ideal of its own flight condition", Target("at_least", bound=1.0),
               K_REASON + "; " + ISSUE_20, _power_curve_k, optimisation=True),
)
BY_KEY = {c.key: c for c in COMPARISONS}


def comparison_rows(engine, resolution=None, optimise=False, stream=None) -> list:
    """One row per declared comparison (the power-curve rows "not run" without optimise)."""
    ctx = Context(engine, resolution, stream)
    grid = resolution or model.Resolution(100, 1000)
    rows = []
    for c in COMPARISONS:
        row = {"key": c.key, "comparison": c.label, "datum": c.datum, "datum_text": c.datum_text,
               "source": c.source, "how": c.how, "target": c.target.text(), "reason": c.reason,
               "grid": f"{grid.span_elements} x {grid.time_steps}"}
        if c.optimisation and not optimise:
            rows.append({**row, "ours": None, "ours_text": "", "detail": "", "error_percent": None,
                         "status": NOT_RUN, "status_note": "needs --optimise"})
            continue
        m = c.compute(ctx)
        status, note = status_of(c.target, m.values, c.datum)
        errors = None if c.datum is None else [error_percent(v, c.datum) for v in m.values]
        rows.append({**row, "ours": list(m.values), "ours_text": m.shown, "detail": m.detail,
                     "error_percent": errors, "status": status, "status_note": note})
    return rows


# -- printing and the docs' block -------------------------------------------------------------------
def error_text(row) -> str:
    if not row["error_percent"]:
        return ""
    return " / ".join(f"{e:+.1f} %" for e in row["error_percent"])


def status_text(row) -> str:
    return row["status"] + (f" ({row['status_note']})" if row["status_note"] else "")


def format_table(rows) -> str:
    """The plain-text table the command prints."""
    cols = (("comparison", lambda r: r["comparison"]), ("datum", lambda r: r["datum_text"]),
            ("ours", lambda r: r["ours_text"]), ("error", error_text), ("target", lambda r: r["target"]),
            ("status", status_text))
    cells = [[f(r) for _, f in cols] for r in rows]
    widths = [max(len(name), *(len(c[i]) for c in cells)) for i, (name, _) in enumerate(cols)]
    lines = ["  ".join(name.ljust(w) for (name, _), w in zip(cols, widths)).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(cell, widths)).rstrip() for cell in cells]
    missed = [r for r in rows if r["status"] in (GOAL_MISSED, TARGET_MISSED)]
    optimised = any(r["status"] != NOT_RUN for r in rows if BY_KEY[r["key"]].optimisation)
    lines.append(f"package defaults; evaluations on {rows[0]['grid']}, float64; power curve: "
                 + ("reduced-protocol optima (20 x 200 search, re-evaluated on the case grid)" if optimised
                    else "not run (--optimise)")
                 + f"; {len(missed)} of {sum(r['status'] not in (REPORTED, NOT_RUN) for r in rows)} targets missed")
    return "\n".join(lines)


BLOCK_START = "<!-- generated: python -m taichi_flap validate --independent --optimise --write docs/VALIDATION.md -->"
BLOCK_END = "<!-- end generated -->"
HEADER = ("| comparison | data (source) | ours, package defaults | error | target | status |\n"
          "|---|---|---|---|---|---|")


def markdown_row(row) -> str:
    ours = row["ours_text"] + (f" ({row['detail']})" if row["detail"] else "")
    cells = (row["comparison"], f"{row['datum_text']} ({row['source']})", ours, error_text(row), row["target"],
             status_text(row))
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def markdown_notes() -> str:
    """How each row is computed and why its target: from the declarations, no numbers; rows that
    share all of it (the robofly drag angles, the power-curve speeds) share one note."""
    groups = []
    for c in COMPARISONS:
        text = (f"ours = {c.how}. Target: {c.target.text()}; why: {c.reason}."
                + (f" Where missed, the gap: {c.gap}." if c.gap else ""))
        if groups and groups[-1][1] == text:
            groups[-1][0].append(c.label)
        else:
            groups.append(([c.label], text))
    return "\n".join(f"- **{'; '.join(labels)}**: {text}" for labels, text in groups)


def markdown_block(rows, stored=None) -> str:
    """The docs' block; rows not run this time (the power curve without --optimise) keep their
    line from `stored` ({label: line}, the block as it stood)."""
    stored = stored or {}
    lines = []
    for row in rows:
        if row["status"] == NOT_RUN and row["comparison"] in stored:
            lines.append(stored[row["comparison"]])
        else:
            lines.append(markdown_row(row))
    return "\n".join([BLOCK_START, HEADER, *lines, "", markdown_notes(), BLOCK_END])


def stored_lines(text: str) -> dict:
    """{first cell: line} of the table rows in the document's generated block."""
    block = block_of(text)
    out = {}
    for line in block.splitlines():
        m = re.match(r"^\| (.+?) \| ", line)
        if m and m.group(1) in {c.label for c in COMPARISONS}:
            out[m.group(1)] = line
    return out


def block_of(text: str) -> str:
    start, end = text.find(BLOCK_START), text.find(BLOCK_END)
    if start < 0 or end < start:
        raise ValueError(f"no generated block ({BLOCK_START} ... {BLOCK_END})")
    return text[start:end + len(BLOCK_END)]


def rewritten(text: str, rows) -> str:
    """The document with its generated block replaced by one from these rows."""
    old = block_of(text)
    return text.replace(old, markdown_block(rows, stored_lines(text)), 1)
