"""Wall time of one study (a sweep or a multi-start) on each executor, for docs/SCALING.md:

    python -m taichi_flap bench --study cases/dragonfly_accel_sweep.yaml \\
        --set optimise.restarts=3 --set optimise.max_iterations=20 [--executors in_process,processes,dask]

Each executor runs the same tasks into its own folder under --out, from a cold start of its
processes (in process: Taichi init and kernel load in this process; processes / dask: the worker
pool or LocalCluster started and warmed up), so that each wall time is what a user waits. Per
executor: the wall time, the start-up (until the first task starts, from the tasks' task.json), the
sum of the tasks' own times (run_task, inside the worker), and the overhead per task:
(wall - start-up - task time / workers) x workers / tasks, the time a task costs beyond its own
work (scheduling, transfer, waiting for a free worker at the end). The optima of every executor are
compared with the first one's, bit for bit.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import shutil
import time

import yaml

from ..runs.files import read_json, write_json

EXECUTOR_NAMES = ("in_process", "processes", "dask")
COMPARED = ("optimum_kinematics", "lift_to_weight", "thrust_to_weight", "power_to_weight_W_per_kg", "search_grid",
            "evaluations", "stop_reason")


def case_with(path, settings, out_dir):
    """The case file with `key.sub=value` settings applied (values read as YAML), written to
    out_dir/case.yaml and loaded from there."""
    from ..case import CaseError, load_case

    data = yaml.safe_load(Path(path).read_text())
    for item in settings:
        if "=" not in item or not item.split("=", 1)[0].strip():
            raise CaseError(path, f"--set {item}", "give KEY=VALUE, e.g. --set optimise.restarts=3")
        dotted, value = item.split("=", 1)
        *parents, last = dotted.split(".")
        node = data
        for k in parents:
            node = node.setdefault(k, {})
        node[last] = yaml.safe_load(value)
    if data.get("optimise", {}).get("seeds") is not None:
        data["optimise"].pop("seed", None)
    out = Path(out_dir) / "case.yaml"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_case(out)


def _executor(name, case, workers):
    from .executors import InProcessExecutor, LocalProcessExecutor, warm_up

    if name == "in_process":
        return InProcessExecutor(warm_up(case, case.engine.threads))
    if name == "processes":
        return LocalProcessExecutor(workers)
    from .dask_executor import DaskExecutor

    return DaskExecutor(None, workers=workers, threads=case.engine.threads)


def time_study(case, name, out_dir, workers=2) -> dict:
    """Run the study on one executor from a cold start; its timings (module docstring)."""
    from .multistart import run_multistart
    from .sweep import run_sweep

    shutil.rmtree(out_dir, ignore_errors=True)  # every task from scratch
    t0_unix, t0 = time.time(), time.perf_counter()
    executor = _executor(name, case, workers)
    if case.sweep:
        run_sweep(case, out_dir, executor=executor, figures=False)
    else:
        run_multistart(case, out_dir, executor=executor, figures=False)
    wall = time.perf_counter() - t0
    records = [read_json(f) for f in sorted(Path(out_dir).rglob("task.json"))]
    startup = min(r["started_unix_s"] for r in records) - t0_unix
    busy = sum(r["wall_s"] for r in records)
    slots = executor.slots
    return {"executor": name, "tasks": len(records), "workers": slots, "wall_s": wall, "startup_s": startup,
            "task_time_s": busy, "overhead_per_task_s": (wall - startup - busy / slots) * slots / len(records)}


def optima(out_dir) -> dict:
    return {str(f.parent.relative_to(out_dir)): {k: s.get(k) for k in COMPARED}
            for f in sorted(Path(out_dir).rglob("summary.json"))
            if (s := read_json(f)).get("kind") == "optimisation"}


def format_rows(rows) -> str:
    base = next((r for r in rows if r["executor"] == "in_process"), rows[0])["wall_s"]
    lines = ["| executor | tasks | workers | wall time (s) | start-up (s) | sum of task times (s) | "
             "overhead per task (s) | speed-up vs in process | same optima |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['executor']} | {r['tasks']} | {r['workers']} | {r['wall_s']:.1f} | {r['startup_s']:.1f} | "
                     f"{r['task_time_s']:.1f} | {r['overhead_per_task_s']:.2f} | {base / r['wall_s']:.2f} | "
                     f"{'yes' if r['identical'] else 'NO'} |")
    return "\n".join(lines)


def main(argv) -> int:
    ap = argparse.ArgumentParser(prog="python -m taichi_flap bench --study",
                                 description="Wall time of one study on each executor (docs/SCALING.md).")
    ap.add_argument("--study", required=True, help="a sweep or multi-start case file")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="change a case key for the measurement, e.g. optimise.max_iterations=20 (repeatable)")
    ap.add_argument("--executors", default=",".join(EXECUTOR_NAMES))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/scaling")
    ap.add_argument("--json", help="also write the rows to this JSON file")
    args = ap.parse_args(argv)
    out = Path(args.out)
    case = case_with(args.study, args.set, out)
    rows, reference = [], None
    for name in args.executors.split(","):
        row = time_study(case, name, out / name, args.workers)
        found = optima(out / name)
        reference = reference or found
        row["identical"] = found == reference
        rows.append(row)
        print(f"{name}: {row['wall_s']:.1f} s", flush=True)
    print(format_rows(rows))
    if args.json:
        write_json(args.json, {"case": str(out / "case.yaml"), "settings": args.set, "rows": rows})
    return 0
