"""docs/CASES.md, generated from the case schema (every key, unit, default, rule and meaning).

`python -m taichi_flap keys` prints it, `python -m taichi_flap keys --write docs/CASES.md` writes
it; tests/test_keys_doc.py checks that the committed file is up to date. The keys, units, defaults
and rules come from taichi_flap.case.schema (itself generated from the declarations); what is
written here is each key's meaning (MEANINGS, checked to cover every key) and the prose around
the tables.
"""
from __future__ import annotations

import math

from . import insects
from ..model import kinematic_forms
from ..model.options import OPTIONS
from ..model.parameters import FIELD_ALIASES, FORMS, PARAMETERS, SERIES_ANGLES, SERIES_FIELD_TERMS
from .kinematics import SERIES_BLOCKS, TIME_SERIES_KEYS
from .settings import ISLANDS_WITH_POLISH, MIN_ISLAND_PARTICLES
from .schema import (BODY_KEYS, ENGINE_KEYS, FLIGHT_KEYS, INDUCTION_KEYS, INSECT_KEYS, MOMENTUM_KEYS,
    OPTIMISE_KEYS, REQUIRED, RESOLUTION_KEYS, SWEEP_KEYS, TOP_KEYS, WING_KEYS, MODES, OBJECTIVES)

MEANINGS = {
    "top": {
        "name": "name of the case (default: the file name); the run folder is runs/<name>",
        "description": "free text, copied into summary.json",
        "mode": f"what to do: {', '.join(MODES)} (evaluate the given kinematics, or optimise them for that flight mode)",
        "insect": "the insect: a library name, a mapping with `base:` and overrides, or the full section",
        "flight": "the flight condition",
        "kinematics": "the wing motion (mode evaluate); with a hindwing as `forewing:` and `hindwing:`",
        "optimise": "the search (optimisation modes): `parameters:` with [lower, upper] for each free one",
        "model": "the model options (readings of the thesis), `induction:` and `momentum:`",
        "resolution": "the grid: span elements and time steps per cycle",
        "engine": "where and in which precision the kernels run",
        "compare_shapes": "other planforms to evaluate the same kinematics with (mode evaluate)",
        "sweep": f"one key ({', '.join(SWEEP_KEYS)}) and a list of values: one optimisation per value",
    },
    "insect": {"body_mass_mg": "body mass m_insect (the weight W = m g the forces are compared with)",
               "base": "a library insect whose keys the others here replace (see Insect library)"},
    "wing": {
        "span_mm": "wing length R (root to tip) of one wing",
        "mean_chord_mm": "mean chord c_bar = S / R of one wing",
        "mass_mg": "mass of one wing (the wing inertia, Eq. 3-15)",
        "thickness_mm": "wing thickness b_t (added mass m_11 and I_a, Eq. 3-18; not given in the thesis)",
        "shape": "planform: tear_drop (Eq. 3-1), the thesis's real wings (Eqs. 3-2, 3-3) or a chord table",
        "real_wing_scaling": "real wings: keep the measured mean chord (mean_chord) or scale by the span (span)",
        "chord_table": "shape table: {span: [r/R, ...], chord: [c/R, ...]}, piecewise linear",
        "drag_coefficient_0": "C_D(0) of Eq. 3-34 (Table 3-4)",
        "drag_coefficient_90": "C_D(90 deg) of Eq. 3-34 (Table 3-4)",
        "rotational_coefficient": "rotational circulation coefficient C_r of Eq. 3-17 as printed (model.rotational_force: thesis_printed)",
        "rotation_axis": "pitch axis x0 as a chord fraction from the leading edge (0.25: quarter chord, the thesis's C_r = pi); "
                         "the derived rotational force (Eq. 3-17, model.rotational_force: thin_airfoil)",
        "translational_coefficient": "translational lift coefficient C_t; not given: from the aspect ratio (Eq. 3-19)",
        "viscous_torque_mu1": "viscous torque coefficient mu_1 (Eq. 3-22)",
        "viscous_torque_mu2": "viscous torque coefficient mu_2 (Eq. 3-22)",
    },
    "flight": {"speed_m_s": "flight speed V along the path (Eq. 3-12), 0 for hover",
               "air_density_kg_m3": "air density rho (3.1.4: 1.225 at sea level)",
               "climb_angle_deg": "flight path angle gamma above the horizontal: > 0 climbing, < 0 descending, "
                                  "0 level (needs a speed > 0; docs/MODEL.md section 15)"},
    "body": {"frontal_area_mm2": "body frontal area S_f; drag D = 1/2 rho V^2 S_f C_D (docs/MODEL.md section 14)",
             "wetted_area_mm2": "body wetted area S_w, the alternative reference area of C_D",
             "drag_coefficient": "body drag coefficient C_D on the area given",
             "drag_area_mm2": "parasite drag area S C_D, instead of an area and a coefficient",
             "source": "where the body values come from (copied into summary.json)"},
    "induction": {
        "max_iterations": "iteration limit of the fixed-point solve for a, a' (3.2.3)",
        "tolerance": "stopping test: relative change of a and a' (docs/MODEL.md section 6)",
        "tolerance_floor": "floor of the value the change is relative to",
        "initial": "initial a and a'",
        "limit": "limiter: a and a' are held in [0, limit]",
    },
    "momentum": {
        "wake_factor": "tandem: the hindwing sees this times the forewing's induced velocity, 1 (disc) to 2 "
                       "(developed wake) (docs/MODEL.md section 6b, Eq. M-8)",
        "tolerance": "bracket or step of the inflow angle at which an annulus has converged, rad (Eq. M-3)",
        "max_iterations": "false-position steps per annulus after the start (in each phase: the coarse start, the full grid)",
        "balance_min_intervals": "the momentum balance's cycle mean (Eq. M-2) is taken over every m-th time step, m the "
                                 "largest divisor of time_steps - 1 that leaves at least this many intervals; at least "
                                 "time_steps - 1: every step (docs/MODEL.md section 6b)",
    },
    "resolution": {"span_elements": "blade elements per wing", "time_steps": "time steps over one cycle, both ends"},
    "engine": {"arch": "cpu, or gpu (CUDA; falls back to the CPU)", "precision": "f64 or f32 in the kernels",
               "threads": "CPU threads (default: all)"},
    "optimise": {
        "parameters": "each kinematic key: a value (fixed) or [lower, upper] (free); Fourier coefficients one by one",
        "seed": "random seed of the particle swarm",
        "particles_per_dimension": "swarm size per free parameter (thesis: 10)",
        "particles": "swarm size (overrides particles_per_dimension)",
        "max_iterations": "iteration limit (thesis: 1000)",
        "tolerance": "stop when the best cost changed less than this over `window` iterations",
        "window": "iterations of the stopping test",
        "checkpoint_every": "iterations between checkpoints (checkpoint.npz, iteration_history.csv)",
        "lift_to_weight_min": "constraint L/W >= this",
        "available_power_W_per_kg": "power available (accelerating flight) or the power cap, W/kg",
        "thrust_to_weight_tolerance": "trim band: hover |T/W| <= it; level flight D/W <= T/W <= D/W + it",
        "search_resolution": "a coarser grid for the search; the optimum is re-evaluated on `resolution`",
        "search_margin": "on the coarser grid, L/W >= L_min (1 + margin)",
        "objective": f"one of {', '.join(OBJECTIVES)} (default: the mode's)",
        "executor": "sweeps and multi-start: tasks in this process, in local processes or on Dask "
                    "(docs/SCALING.md)",
        "same_frequency": "two pairs: the hindwing flaps at the forewing's frequency",
        "workers": "executor processes, or dask without a scheduler (a LocalCluster): local worker processes",
        "seeds": "multi-start: one independent optimisation per seed; best and spread across seeds",
        "restarts": "multi-start: seeds seed, seed + 1, ..., seed + restarts - 1",
        "agreement_tolerance": "multi-start: seeds agree when feasible with an objective within this "
                               "(relative) of the best's",
        "scheduler": "executor dask: address of a running scheduler (else $TAICHI_FLAP_SCHEDULER, "
                     "else a LocalCluster)",
        "polish": "after the swarm, a local SLSQP polish on the search grid, then on the full grid, with its KKT "
                  "certificate (summary.json `certificate`); false: the thesis PSO as printed",
        "global_phase": "the global phase before the polish: pso, the particle swarm (islands with restarts "
                        "with the polish), or cmaes, CMA-ES with IPOP restarts (pycma, an optional extra: "
                        "pip install cma), on the swarm's evaluation budget, particles x (max_iterations + 1), "
                        "integer parameters enumerated (docs/OPTIMISATION.md, seventh round)",
        "cmaes_sigma0": "global_phase cmaes: CMA-ES's initial step size, in box widths (each run's mean is "
                        "uniform in the box)",
        "islands": "the swarm's ring split into this many disjoint rings of consecutive particles, searching "
                   f"independently in one batch (default: {ISLANDS_WITH_POLISH} with the polish, fewer where an island "
                   f"would hold under {MIN_ISLAND_PARTICLES} particles; 1 without it: the thesis PSO as printed); "
                   "the polish takes its starts from every island in turn",
        "island_restart_window": "an island whose best improved by no more than `island_restart_tolerance` over "
                                 "this many iterations of its attempt is re-initialised (uniform in the box, as at "
                                 "iteration 0), its personal bests archived: they count for the global best and "
                                 "supply polish starts; the search stops by `swarm_stop` (default: "
                                 "`window` with the polish, no restarts without it; 0: no restarts)",
        "island_restart_tolerance": "relative improvement of an island's best below which `island_restart_window` "
                                    "restarts it (default: 1e-2 with the polish, `tolerance` without it; `tolerance` "
                                    "before issue 19's tenth round)",
        "swarm_stop": "the tolerance stopping rule with island restarts: global_best, the thesis's rule on the "
                      "global best (it improved by no more than `tolerance` over `window` iterations), or "
                      "every_island, wait until every island has completed an attempt begun after the global "
                      "best last improved by more than `tolerance` (default: global_best with the polish, "
                      "every_island without it; every_island before issue 19's tenth round; docs/OPTIMISATION.md)",
        "polish_starts": "the best distinct personal bests of the swarm polished on the search grid; the best kept "
                         "(continued there if its share ran out), then polished on the full grid to SLSQP ftol 1e-10 "
                         "(default: one per search, an island's live or archived attempt, at least 8 and at most 16, "
                         "the best searches first; 8 before issue 19's eighth round, every search before its tenth)",
        "polish_max_iterations": "SLSQP iterations per polish (per start and integer value)",
        "polish_budget": "the polish evaluates at most this times the swarm's evaluations (an equal share per start; "
                         "the best start's continuation half of what is left, the full grid the rest; when spent the "
                         "best point so far is kept)",
        "polish_differences": "the finite differences of the search-grid polishes (every start, the best one's "
                              "continuation): forward, n + 1 members per gradient at the step 2 eps^(1/2), or "
                              "central, 2n + 1 (docs/OPTIMISATION.md, tenth round); the full-grid polish and its "
                              "certificate are always central",
        "kkt_tolerance": "certified when the KKT residuals (relative objective change per box width) are below this",
    },
}

VOCABULARY = """\
## Vocabulary: the thesis's terms and the field's

The case keys use the thesis's (Faisal 2016) names; the field's standard terms (Ellington 1984;
Willmott & Ellington 1997) are accepted as aliases (see the kinematics section).

| thesis (case key) | symbol | the field's term |
|---|---|---|
| weaving angle | phi | **stroke** (positional) angle, in the stroke plane |
| flapping angle | theta | **deviation** (elevation) angle, out of the stroke plane |
| pitching angle | eta | **rotation** (feathering) angle, about the span |
| stroke-plane angle | beta | stroke-plane angle from the horizontal |
| `*_amplitude_deg` | phi_m, theta_m, eta_m | **semi-amplitude**: half the peak-to-peak amplitude. The field's *stroke amplitude* Phi is peak to peak: Phi = 2 phi_m (a bumblebee's 116 deg is `weaving_amplitude_deg: 58` or `stroke_amplitude_deg: 116`) |
| `*_offset_deg` | phi_0, theta_0, eta_0 | mean angle (theta_0 of a coned stroke: the coning angle) |

Frames (docs/ARCHITECTURE.md): earth (e) -> stroke plane (R_beta) -> wing (phi, theta) -> blade (eta).
"""


def _cell(text) -> str:
    """Text for a Markdown table cell (a '|' would end the cell)."""
    return str(text).replace("|", "\\|")


def _yaml_value(v) -> str:
    return f"`{str(v).lower()}`" if isinstance(v, bool) else f"`{v}`"


def _rule(key) -> str:
    if key.check is None:
        return "true or false" if key.kind == "bool" else ""
    probe = {"float": 0.0, "int": 0, "str": "", "bool": False}.get(key.kind, 0)
    try:
        return key.check(probe)[1].replace("must be ", "")
    except TypeError:
        return ""


def _default(key) -> str:
    if key.default is REQUIRED:
        return "**required**"
    if key.default is None:
        return "(none)"
    if isinstance(key.default, float):
        return "pi" if key.default == math.pi else f"{key.default:g}"
    return f"`{key.default}`" if isinstance(key.default, str) else str(key.default).lower() \
        if isinstance(key.default, bool) else str(key.default)


def _unit(name) -> str:
    for suffix, unit in (("_mm", "mm"), ("_mg", "mg"), ("_m_s", "m/s"), ("_deg", "deg"), ("_hz", "Hz"),
                         ("_W_per_kg", "W/kg")):
        if name.endswith(suffix):
            return unit
    return ""


def _table(keys, meanings, section) -> list:
    lines = ["| key | unit | default | allowed | meaning |", "|---|---|---|---|---|"]
    for name, key in keys.items():
        if name not in meanings:
            raise KeyError(f"no meaning for {section}.{name} in keys_doc.MEANINGS")
        lines.append(f"| `{name}` | {_unit(name)} | {_default(key)} | {_cell(_rule(key))} | {_cell(meanings[name])} |")
    return lines


def _parameter_rule(p) -> str:
    if p.choices:
        return "one of " + ", ".join(map(str, p.choices))
    return p.check(p.lower)[1].replace("must be ", "")


def cases_markdown() -> str:
    """The text of docs/CASES.md."""
    out = ["# Case files: every key", "",
           "Generated from the case schema by `python -m taichi_flap keys --write docs/CASES.md`; do not edit "
           "by hand (tests/test_keys_doc.py checks it is up to date). A case is a YAML file; lengths in mm, "
           "masses in mg, angles in degrees, speeds in m/s. Every problem of a case is reported at once, "
           "with a \"did you mean\" for a near miss.", "", VOCABULARY,
           "## Top level", "", "| key | meaning |", "|---|---|"]
    out += [f"| `{k}` | {MEANINGS['top'][k]} |" for k in TOP_KEYS]
    out += ["", "## `insect:`", "",
            "A library name (`insect: fruit_fly`), a library insect with overrides (`insect: {base: fruit_fly, "
            "body_mass_mg: 1.0, wing: {span_mm: 2.5}}`), or the whole section. A notice is printed (and listed "
            "under `notices` in summary.json) for every value taken from another insect: a library record's "
            "borrowed values, and any aerodynamic coefficient left out (its default is the thesis hawk moth's). "
            "A name (and `base:`) is one of the library's names below, never a path: an insect of your own is "
            "written as the whole section, which the case file's strict reader reads.",
            ""]
    out += _table({**INSECT_KEYS}, MEANINGS["insect"], "insect")
    out += [f"| `base` |  |  | {', '.join(insects.available())} | {MEANINGS['insect']['base']} |",
            "| `wing` |  | **required** |  | the (fore)wing pair: the keys below |",
            "| `hindwing` |  | (none) |  | a second pair in the forewing's slipstream (3.2.2): the keys below |",
            "| `body` |  | (none: no body drag) |  | the body's parasite drag in forward flight: the keys below |",
            "", "### `insect.body:`", ""]
    out += _table(BODY_KEYS, MEANINGS["body"], "body")
    out += ["", "### `insect.wing:` and `insect.hindwing:`", ""]
    out += _table(WING_KEYS, MEANINGS["wing"], "wing")
    out += ["", "## `kinematics:`", "",
            "One wing pair: the keys directly; two pairs: `forewing:` and `hindwing:` mappings, each with its own "
            "form. `form:` chooses how the motion is given:", "", "| form | meaning |", "|---|---|"]
    out += [f"| `{f.name}` | {f.meaning} |" for f in FORMS]
    out += ["", "### `form: parameters_14` (the default): Eqs. 3-4..3-6", "",
            "phi = phi_m / asin(K) asin(K sin(2 pi f t + Phi_phi)) + phi_0; "
            "theta = theta_m cos(2 pi N f t + Phi_theta) + theta_0; "
            "eta = eta_m / tanh(C_eta) tanh(C_eta sin(2 pi f t + Phi_eta)) + eta_0.", "",
            "| key | symbol | unit | default | allowed | meaning (the field's term) |", "|---|---|---|---|---|---|"]
    for p in PARAMETERS:
        default = "**required**" if p.default is None else f"{p.default:g}"
        out.append(f"| `{p.key}` | {p.symbol} | {p.unit} | {default} | {_parameter_rule(p)} | {p.field_term} |")
    out += ["", "The field's names are accepted instead (give one of the two):", "",
            "| alias | case key | conversion | what it is |", "|---|---|---|---|"]
    for alias, (target, factor, what) in FIELD_ALIASES.items():
        conv = "same value" if factor == 1.0 else f"case key = {factor:g} x alias (peak to peak -> semi-amplitude)"
        out.append(f"| `{alias}` | `{target}` | {conv} | {what} |")
    out += ["", "### `form: fourier`", "",
            "x(t) = mean + sum_k amplitude_k cos(2 pi k f t + phase_k) = mean + sum_k [cos_k cos(2 pi k f t) + "
            "sin_k sin(2 pi k f t)], t from the start of the cycle, degrees (cos_k = amplitude_k cos(phase_k), "
            "sin_k = -amplitude_k sin(phase_k); amplitude_k is a semi-amplitude). Any number of harmonics per "
            "angle; one block per angle, an angle without a block stays 0. Written by `python -m taichi_flap fit`.",
            "", "| key | unit | default | meaning |", "|---|---|---|---|",
            "| `form` |  | `parameters_14` | `fourier` |",
            f"| `frequency_hz` | Hz | **required** | {PARAMETERS[0].field_term} |",
            f"| `stroke_plane_angle_deg` | deg | **required** | {PARAMETERS[1].field_term} |"]
    for angle, field in zip(SERIES_ANGLES, SERIES_FIELD_TERMS):
        names = SERIES_BLOCKS[angle]
        out.append(f"| `{names[0]}` (or `{names[1]}`, `{names[2]}`) | deg | 0 | the {field} angle: "
                   f"`{{mean, amplitude: [...], phase: [...]}}` or `{{mean, cos: [...], sin: [...]}}` |")
    out += ["", "Each entry: mean in [-360, 360], amplitude in [0, 360], phase in [-360, 360], cos and sin in "
            "[-360, 360]. In `optimise.parameters` each entry (also inside the lists) may be [lower, upper].", "",
            "### `form: time_series`", "",
            "A table of the three angles over one cycle, interpolated by the trigonometric interpolant through "
            "every sample (continuous velocity and acceleration), evaluated as that Fourier series. A last sample "
            "at the end of the cycle must repeat the first. Every cell is a finite number (no NaN, inf, booleans "
            "or quoted numbers), no column is given twice or unknown, and a table has at most "
            f"{kinematic_forms.MAX_TABLE_SAMPLES} rows (a CSV file at most {kinematic_forms.MAX_TABLE_BYTES} bytes, "
            "checked before it is read); equally spaced samples are interpolated by the FFT, unequally spaced ones "
            f"exactly up to {kinematic_forms.MAX_UNEVEN_SAMPLES} samples.", "", "| key | meaning |", "|---|---|"]
    ts = {"form": "`time_series`",
          "table": "a CSV file (relative to the case file) or a mapping of columns: the time, `t` (s) or "
                   "`t_over_T`, and the angles in degrees, `weaving_deg`/`stroke_deg`/`phi_deg`, "
                   "`flapping_deg`/`deviation_deg`/`theta_deg`, `pitching_deg`/`rotation_deg`/`eta_deg`",
          "frequency_hz": "required with `t_over_T`; with `t` in seconds the cycle is taken from the table",
          "stroke_plane_angle_deg": "**required**: " + PARAMETERS[1].field_term}
    out += [f"| `{k}` | {ts[k]} |" for k in TIME_SERIES_KEYS]
    out += ["", "## `flight:`", ""] + _table(FLIGHT_KEYS, MEANINGS["flight"], "flight")
    out += ["", "## `model:`", "", "Every reading of the thesis that is a setting (docs/MODEL.md); the default first.",
            "", "| key | allowed (default first) | meaning |", "|---|---|---|"]
    out += [f"| `{o.name}` | {', '.join(_yaml_value(v) for v in o.values)} | {_cell(o.meaning)} |" for o in OPTIONS]
    out += ["", "`model.coefficient_table:` (with `coefficients: table`): `{alpha_deg: [...], lift: [...], drag: [...]}`, "
            "alpha from 0 to 90 deg, C_L odd and C_D even in alpha (docs/MODEL.md section 8)."]
    out += ["", "### `model.induction:`", ""] + _table(INDUCTION_KEYS, MEANINGS["induction"], "induction")
    out += ["", "### `model.momentum:`", ""] + _table(MOMENTUM_KEYS, MEANINGS["momentum"], "momentum")
    out += ["", "## `resolution:` (also `optimise.search_resolution:`)", ""]
    out += _table(RESOLUTION_KEYS, MEANINGS["resolution"], "resolution")
    out += ["", "## `engine:`", ""] + _table(ENGINE_KEYS, MEANINGS["engine"], "engine")
    out += ["", "## `optimise:`", ""] + _table(OPTIMISE_KEYS, MEANINGS["optimise"], "optimise")
    out += ["", "## Insect library", "", "`insect: <name>`; each value with its source, or why it is borrowed.", "",
            insects.source_table()]
    return "\n".join(out).rstrip() + "\n"
