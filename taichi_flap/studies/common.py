"""What the three studies share: the bundled default cases, the engine, the run header, the figures
of one model evaluation, the % change and the closing write of summary.json and figures/."""
from __future__ import annotations

import datetime as _dt
import io
import math
from pathlib import Path
import time

from .. import __version__, model
from ..case import Case
from ..runs.files import write_json
from ..cases import case_path

STUDIES = ("sensitivity", "convergence", "plunge")

DEFAULT_CASES = {
    "sensitivity": "hawkmoth_table_4_1_V5.yaml",
    "convergence": "hawkmoth_table_4_1_V0.yaml",
    "plunge": "ol_plunge.yaml",
}


def bundled_case(name: str) -> str:
    """A bundled case file: the repository's cases/ folder, or the installed copy."""
    return str(case_path(name))


def engine_for(case: Case):
    from ..engine.taichi_engine import Engine

    return Engine(arch=case.engine.arch, precision=case.engine.precision, threads=case.engine.threads)


def run_header(case: Case, study: str) -> dict:
    return {
        "package": "taichi_flap", "version": __version__, "kind": "study", "study": study,
        "case": case.name, "case_file": case.path, "description": case.description,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def figures_of_case(engine, case: Case, resolution=None) -> dict:
    """Cycle-mean figures of the case's one parameter set (one engine call)."""
    r = engine.evaluate(case.parameters[None, :], case.insect, case.flight, case.options,
                        resolution or case.resolution, layouts=case.layouts or None)
    weight = case.insect.body_mass * model.GRAVITY
    lw, tw = float(r["lift_to_weight"][0]), float(r["thrust_to_weight"][0])
    pw = float(r["power_total_per_kg"][0])
    return {
        "lift_to_weight": lw, "thrust_to_weight": tw,
        "power_to_weight_W_per_kg": pw,
        "power_aero_W_per_kg": float(r["power_aero_per_kg"][0]),
        "power_inertial_W_per_kg": float(r["power_inertial_per_kg"][0]),
        "total_force_N": weight * math.hypot(lw, tw),
        "power_W": pw * case.insect.body_mass,
        "induction_not_converged_fraction": float(r["induction_not_converged_fraction"][0]),
    }


def percent_change(x, x0):
    """100 (x / x0 - 1); NaN where x0 is 0 or either value is not finite."""
    if x0 == 0 or not (math.isfinite(x) and math.isfinite(x0)):
        return float("nan")
    return 100.0 * (x / x0 - 1.0)


def finish(summary: dict, out_dir, t0, figures, pdf) -> dict:
    """Write the study's summary.json, then its figures (drawn from the files), and return it."""
    summary["wall_time_s"] = time.perf_counter() - t0
    write_json(Path(out_dir) / "summary.json", summary)
    if figures:
        from ..figures.studies import study_figures

        summary["figures"] = [str(p) for p in study_figures(out_dir, pdf=pdf)]
        write_json(Path(out_dir) / "summary.json", summary)
    return summary


def null_stream():
    return io.StringIO()
