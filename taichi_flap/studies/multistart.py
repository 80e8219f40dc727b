"""Multi-start optimisation and the running of a study's tasks.

`optimise.seeds: [1, 2, 3]` (or `restarts: N`: seeds seed, seed + 1, ..., seed + N - 1) repeats an
optimisation case with each seed as an independent task, because one seed is not an answer. A study
is a list of conditions (one for a single case, one per sweep value) x seeds; each task writes
its own run folder (`DIR/seed_N`, or `DIR/<condition>/seed_N` in a sweep) and runs in the executor
the case names (taichi_flap.studies.executors, docs/SCALING.md).

The result of a multi-start (DIR/summary.json, kind "multistart", and multistart.csv) reports:
- the best seed, by Deb's rule on the full grid (feasible first, then the objective; of infeasible
  ones the smallest violation);
- the spread across seeds of the objective and of every free parameter (phases, and the hindwing's
  phase lead, on the circle: the shortest arc holding every seed's value);
- each seed's certificate in brief (optimiser, certified, KKT residual, evaluations with the
  polish's) and the list of certified seeds;
- which seeds agree with the best: feasible, with an objective within `agreement_tolerance`
  (relative, default 1 %) of the best's. Why 1 %: twice the 0.5 % grid error allowed on the search
  grid (optimise.search_margin); closer optima cannot be told apart by the search. Each seed's
  largest parameter distance from the best (as a fraction of that parameter's search range) is
  reported beside it, without a threshold.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
import sys
from typing import Callable
import uuid

import numpy as np

from .. import __version__
from .executors import Outcome, StudyProgress, Task
from ..runs.names import flat_by_pair
from ..runs.checkpoint import load_checkpoint
from ..runs.files import read_json, write_csv, write_json

# keys of `optimise` that say how and how often a run is done, not what one run computes: a
# task's fingerprint leaves them out, so a finished seed is kept when executor or seeds change
STUDY_KEYS = ("executor", "workers", "scheduler", "seeds", "restarts", "agreement_tolerance")


def is_multistart(settings) -> bool:
    return settings.seeds is not None or settings.restarts is not None


def seeds_of(settings) -> tuple:
    if settings.seeds is not None:
        return tuple(settings.seeds)
    return tuple(range(settings.seed, settings.seed + (settings.restarts or 1)))


def task_case(case, seed):
    """The single case of one seed: its fingerprint is that of the same case with `seed: N` and
    none of the STUDY_KEYS."""
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in case.raw.items()}
    opt = raw.setdefault("optimise", {})
    for key in STUDY_KEYS:
        opt.pop(key, None)
    opt["seed"] = seed
    name = f"{case.name}_seed_{seed}" if is_multistart(case.optimise) else case.name
    return replace(case, name=name, raw=raw, optimise=replace(case.optimise, seed=seed, seeds=None, restarts=None))


@dataclass(frozen=True)
class Objective:
    """The figure a flight mode optimises, as the user reads it (full grid, summary.json)."""

    name: str
    unit: str
    sense: int  # +1: minimised, -1: maximised
    value: Callable[[dict], float]


OBJECTIVES = {
    "min_power": Objective("P/W", "W/kg", +1, lambda s: s["power_to_weight_W_per_kg"]["total"]),
    "max_efficiency": Objective("eta", "", -1, lambda s: s["propulsive_efficiency"]),
    "max_excess_force": Objective("F_a", "g", -1, lambda s: s["specific_excess_force"]),
}


def objective_of(summary) -> Objective:
    return OBJECTIVES[summary["flight_mode"]["objective"]]


def describe(summary) -> str:
    obj = objective_of(summary)
    return (f"{obj.name} = {obj.value(summary):.4g}{' ' + obj.unit if obj.unit else ''} "
            f"({'feasible' if summary['feasible_at_full_resolution'] else 'INFEASIBLE'})")


def rank(summary) -> tuple:
    """Deb's rule on the full grid as a sort key (smaller is better)."""
    if summary["feasible_at_full_resolution"]:
        return (0, objective_of(summary).sense * objective_of(summary).value(summary))
    return (1, summary["violation_at_full_resolution"])


# ---------------------------------------------------------------------------------------------
# Tasks and their running
def plan(conditions, out_dir, resume=False, figures=True, study=None) -> list:
    """Tasks of [(condition label, case)]: one per seed, in DIR/<label>[/seed_N]."""
    study = study or uuid.uuid4().hex[:12]
    tasks = []
    for label, case in conditions:
        folder = Path(out_dir) / label if label else Path(out_dir)
        many = is_multistart(case.optimise)
        for seed in seeds_of(case.optimise):
            tasks.append(Task(task_case(case, seed), str(folder / f"seed_{seed}" if many else folder), label, seed,
                              study, resume, figures))
    return tasks


def finished(out_dir) -> bool:
    from ..runs.folder import RunFolderError, read_strict_json as read_strictly

    f = Path(out_dir) / "summary.json"
    if not f.is_file():
        return False
    try:  # strictly: a damaged summary is not a finished run (it is run again from its checkpoint)
        s = read_strictly(f)
    except RunFolderError:
        return False
    return s.get("kind") == "optimisation" and s.get("stop_reason") != "interrupted"


def run_tasks(tasks, executor, stream=None) -> list:
    """Run the tasks that are not finished before (with --resume: a folder holding this task's
    finished run is kept), with one progress display on stderr; outcomes in the order of tasks."""
    from ..drivers.optimisation import holds_run_of

    outcomes, todo = {}, []
    best = {}  # condition -> (rank, seed, summary) of the best finished seed so far

    def note_best(o):
        if o.ok and o.summary:
            b = best.get(o.task.condition)
            if b is None or rank(o.summary) < b[0]:
                best[o.task.condition] = (rank(o.summary), o.task.seed, o.summary)

    def best_of(cond):
        b = best.get(cond)
        return "-" if b is None else f"seed {b[1]}, {describe(b[2])}"

    for i, task in enumerate(tasks):
        ours = task.resume and holds_run_of(task.out_dir, task.case)
        if ours and finished(task.out_dir):
            print(f"--- {task.label}: finished before, taken from {task.out_dir}", file=sys.stderr, flush=True)
            outcomes[i] = Outcome(task, "taken", summary=read_json(Path(task.out_dir) / "summary.json"))
            note_best(outcomes[i])
            continue
        if task.resume and not ours and Path(task.out_dir).exists():
            print(f"--- {task.label}: {task.out_dir} holds another case or settings; running it again",
                  file=sys.stderr, flush=True)
        todo.append(i)
    progress = StudyProgress(len(tasks), executor.slots, lambda o: describe(o.summary), best_of, stream)
    for o in outcomes.values():
        progress.done(o)

    class Tracking:  # the executor's progress reports, with the best so far kept up to date
        def __getattr__(self, name):
            return getattr(progress, name)

        def done(self, o):
            note_best(o)
            progress.done(o)

    try:
        for i, o in zip(todo, executor.run([tasks[i] for i in todo], Tracking())):
            outcomes[i] = o
    finally:
        progress.close()
    return [outcomes[i] for i in range(len(tasks))]


# ---------------------------------------------------------------------------------------------
# The multi-start result
def _circular_arc(values_deg) -> float:
    """Shortest arc (deg) of the circle that holds every angle."""
    a = np.sort(np.mod(np.asarray(values_deg, float), 360.0))
    if a.size < 2:
        return 0.0
    gaps = np.diff(np.concatenate([a, a[:1] + 360.0]))
    return float(360.0 - gaps.max())


def _angle_distance(a, b) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def _periodic(key) -> bool:
    """A phase (`..._phase_deg`, a series' `..._phase_K_deg`): an angle on the circle."""
    return "phase" in key.split(".")[-1].split("_")


def _free_values(outcome) -> list:
    """The optimum's free parameters in case units, in the order of summary['free_parameters']: the
    final checkpoint's global best (any kinematic form), else from optimum_kinematics (the 14
    parameters of each pair, 'forewing.frequency_hz' read as kin['forewing']['frequency_hz'])."""
    f = Path(outcome.task.out_dir) / "checkpoint.npz"
    if f.is_file():
        return [float(v) for v in load_checkpoint(f).global_best_position]
    kin = outcome.summary["optimum_kinematics"]
    return [float(kin[k.split(".")[0]][k.split(".")[1]] if "." in k else kin[k])
            for k in outcome.summary["free_parameters"]]


def _spread(values, circular=False) -> dict:
    v = np.asarray(values, float)
    out = {"values": v.tolist(), "min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
           "std": float(v.std()), "spread": _circular_arc(v) if circular else float(v.max() - v.min())}
    if circular:
        out["circular"] = True
    return out


def multistart_summary(case, outcomes, condition="") -> dict:
    """Best seed, spread of the objective and of every free parameter, and the seeds that agree."""
    tol = case.optimise.agreement_tolerance
    ok = [o for o in outcomes if o.ok and o.summary]
    out = {"package": "taichi_flap", "version": __version__, "kind": "multistart", "case": case.name,
           "case_file": case.path, "condition": condition, "seeds": [o.task.seed for o in ok],
           "agreement_tolerance": tol,
           "agreement_rule": f"feasible on the full grid, objective within {100 * tol:g} % of the best's",
           "failed": [{"seed": o.task.seed, "error": o.error or o.status} for o in outcomes if not o.ok]}
    if not ok:
        return out
    i_best = min(range(len(ok)), key=lambda j: rank(ok[j].summary))
    best = ok[i_best]
    s_best = best.summary
    obj = objective_of(s_best)
    values = [obj.value(o.summary) for o in ok]
    best_value = obj.value(s_best)
    free = s_best["free_parameters"]
    bounds = flat_by_pair(s_best["bounds"])  # nested by pair in summary.json (docs/OUTPUTS.md)
    circular = {k: _periodic(k) for k in free}
    values_of = [_free_values(o) for o in ok]
    params = {k: [v[i] for v in values_of] for i, k in enumerate(free)}
    runs = []
    for j, o in enumerate(ok):
        s = o.summary
        agrees = bool(s["feasible_at_full_resolution"] and s_best["feasible_at_full_resolution"]
                      and abs(values[j] - best_value) <= tol * abs(best_value))
        distance = max((_angle_distance(params[k][j], params[k][i_best]) if circular[k]
                        else abs(params[k][j] - params[k][i_best])) / (bounds[k][1] - bounds[k][0])
                       for k in free)
        runs.append({"seed": o.task.seed, "folder": o.task.out_dir, "objective": values[j],
                     "feasible": bool(s["feasible_at_full_resolution"]),
                     "violation": s["violation_at_full_resolution"], "agrees_with_best": agrees,
                     "max_parameter_distance_from_best": float(distance),
                     "lift_to_weight": s["lift_to_weight"], "thrust_to_weight": s["thrust_to_weight"],
                     "power_to_weight_W_per_kg": s["power_to_weight_W_per_kg"]["total"],
                     "stop_reason": s["stop_reason"], "iterations": s["iterations"],
                     "evaluations": s["evaluations"], "wall_time_s": s["wall_time_s"], **_certificate_of(s)})
    objective = _spread(values)
    objective["relative_spread"] = objective["spread"] / abs(best_value) if best_value else None
    spread = {"objective": objective, "parameters": {}}
    for k in free:
        p = _spread(params[k], circular[k])
        p.update(lower=bounds[k][0], upper=bounds[k][1],
                 spread_fraction_of_range=p["spread"] / (bounds[k][1] - bounds[k][0]))
        spread["parameters"][k] = p
    if all("hindwing_lead_deg" in o.summary for o in ok):
        spread["hindwing_lead_deg"] = _spread([o.summary["hindwing_lead_deg"] for o in ok], circular=True)
    out.update(objective={"name": obj.name, "unit": obj.unit, "sense": "min" if obj.sense > 0 else "max",
                          "figure": s_best["flight_mode"]["objective"]},
               best_seed=best.task.seed, best_folder=best.task.out_dir, best_objective=best_value,
               agreeing_seeds=[r["seed"] for r in runs if r["agrees_with_best"]],
               certified_seeds=[r["seed"] for r in runs if r["certified"]], runs=runs, spread=spread)
    return out


def _certificate_of(summary) -> dict:
    """A seed's certificate in brief (its summary.json `certificate`, docs/OUTPUTS.md): optimiser,
    certified, KKT stationarity residual, all evaluations and the polish's."""
    cert = summary.get("certificate") or {}
    kkt = cert.get("kkt") or {}
    return {"optimiser": cert.get("optimiser"), "certified": bool(cert.get("certified", False)),
            "kkt_stationarity": kkt.get("stationarity"),
            "total_evaluations": cert.get("evaluations", summary["evaluations"]),
            "polish_evaluations": cert.get("polish_evaluations", 0)}


def write_multistart(folder, ms, figures=True):
    """summary.json (kind multistart), multistart.csv (one row per seed) and figures/seeds.png."""
    folder = Path(folder)
    write_json(folder / "summary.json", ms)
    if not ms.get("runs"):
        return
    runs = ms["runs"]
    cols = {k: np.array([float(r[k]) for r in runs]) for k in
            ("seed", "objective", "feasible", "violation", "agrees_with_best", "max_parameter_distance_from_best",
             "lift_to_weight", "thrust_to_weight", "power_to_weight_W_per_kg", "iterations", "evaluations",
             "wall_time_s", "certified", "total_evaluations", "polish_evaluations")}
    cols["kkt_stationarity"] = np.array([np.nan if r["kkt_stationarity"] is None else float(r["kkt_stationarity"])
                                         for r in runs])
    for k, p in ms["spread"]["parameters"].items():
        cols[k] = np.array(p["values"])
    write_csv(folder / "multistart.csv", cols)
    if figures:
        from ..figures.multistart import seeds_figure

        seeds_figure(folder)


def condition_columns(ms) -> dict:
    """The multi-start figures of one condition, for a sweep's row."""
    if not ms.get("runs"):
        return {}
    o = ms["spread"]["objective"]
    return {"seeds": len(ms["runs"]), "best_seed": ms["best_seed"], "objective_min": o["min"],
            "objective_max": o["max"], "objective_spread": o["spread"], "seeds_agreeing": len(ms["agreeing_seeds"]),
            "seeds_certified": len(ms.get("certified_seeds", []))}


def format_multistart(ms) -> str:
    """The table printed at the end of a multi-start."""
    if not ms.get("runs"):
        return f"  {ms['condition'] or ms['case']}: no seed finished"
    obj = ms["objective"]
    unit = f" {obj['unit']}" if obj["unit"] else ""
    lines = [f"  {ms['condition'] or ms['case']}: best seed {ms['best_seed']}, {obj['name']} = "
             f"{ms['best_objective']:.4g}{unit}; spread over {len(ms['runs'])} seeds "
             f"{ms['spread']['objective']['spread']:.3g}{unit}; agree within {100 * ms['agreement_tolerance']:g} %: "
             f"seeds {ms['agreeing_seeds']}; certified: seeds {ms.get('certified_seeds', [])}"]
    for r in ms["runs"]:
        lines.append(f"    seed {r['seed']:>4}: {obj['name']} = {r['objective']:.4g}{unit}  "
                     f"{'feasible' if r['feasible'] else 'INFEASIBLE'}  L/W {r['lift_to_weight']:.3f}  "
                     f"P/W {r['power_to_weight_W_per_kg']:.2f} W/kg  max parameter distance "
                     f"{100 * r['max_parameter_distance_from_best']:.0f} % of range"
                     + ("  (agrees)" if r["agrees_with_best"] else "")
                     + ("  certified" if r.get("certified") else "  not certified")
                     + (f" (KKT {r['kkt_stationarity']:.2g})" if r.get("kkt_stationarity") is not None else ""))
    wide = sorted(ms["spread"]["parameters"].items(), key=lambda kv: -kv[1]["spread_fraction_of_range"])[:3]
    lines.append("    widest spread: " + ", ".join(f"{k} {p['spread']:.3g} ({100 * p['spread_fraction_of_range']:.0f} %)"
                                                  for k, p in wide))
    for f in ms["failed"]:
        lines.append(f"    seed {f['seed']}: FAILED {f['error']}")
    return "\n".join(lines)


def run_multistart(case, out_dir, engine=None, resume=False, executor=None, figures=True, stream=None,
                   replace=False) -> dict:
    """A single optimisation case over its seeds: DIR/seed_N per seed, DIR/summary.json. The folder
    is claimed first (refused when used, unless resume or replace; run_folder.claim)."""
    from ..runs import folder as run_folder

    with run_folder.claim(out_dir, resume=resume, replace=replace):
        if resume:  # the whole folder's record: a multi-start of this case and settings
            run_folder.check_resume(out_dir, case, "multistart")
        else:
            run_folder.write_record(out_dir, case, "multistart")
        return _multistart_into(case, Path(out_dir), engine, resume, executor, figures, stream)


def _multistart_into(case, out_dir, engine, resume, executor, figures, stream) -> dict:
    from .executors import make_executor

    tasks = plan([("", case)], out_dir, resume, figures)
    outcomes = run_tasks(tasks, executor or make_executor(case, engine), stream)
    ms = multistart_summary(case, outcomes)
    write_multistart(out_dir, ms, figures)
    return ms


def main_multistart(case, out_dir, resume, figures=True, replace=False) -> int:
    """The CLI's multi-start: prints the table; exit 1 when a seed failed."""
    from ..engine.taichi_engine import Engine

    engine = None
    if case.optimise.executor == "in_process":
        engine = Engine(arch=case.engine.arch, precision=case.engine.precision, threads=case.engine.threads)
    ms = run_multistart(case, out_dir, engine, resume=resume, figures=figures, replace=replace)
    print(f"multi-start {case.name} over seeds {list(seeds_of(case.optimise))}:")
    print(format_multistart(ms))
    print(f"  wrote {out_dir}/summary.json, multistart.csv, figures/seeds.png and seed_N/ per seed")
    return 1 if ms["failed"] else 0

