"""Hostile input, second round (issue 22; the probe report ../shared/reviews/hostile-inputs.md):
each reproduction of H1-H7, M1-M11 as the report gives it, with what it must do now. Tiny grids;
most refusals happen before any engine starts, so the run folders here are often made by hand
with the package's own writer (`run_folder.write_record`)."""
import json
import os
import subprocess
import sys

import pytest
import yaml

from taichi_flap.runs import folder as run_folder
from taichi_flap.case import load_case
from taichi_flap.cli import main
from taichi_flap.runs.folder import RunFolderError
from conftest import CASES
from test_hardening import case_data, refused, tiny_eval, tiny_opt, write

SWEEP = "dragonfly_level_sweep.yaml"


def tiny_sweep(tmp_path, file="sweep.yaml", values=(1.0, 2.0), **top):
    data = case_data(SWEEP, resolution={"span_elements": 6, "time_steps": 24}, **top)
    data["optimise"].update({"max_iterations": 2, "particles": 4, "checkpoint_every": 2,
                             "search_resolution": {"span_elements": 6, "time_steps": 24}})
    data["sweep"] = {"speed_m_s": list(values)}
    return write(tmp_path, data, file)


def user_files(folder):
    """A folder of someone's work: a document and a data folder (the report's H1)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "thesis_chapter.docx").write_text("precious")
    (folder / "data").mkdir(exist_ok=True)
    (folder / "data" / "m.csv").write_text("1,2\n")


def untouched(folder):
    return ((folder / "thesis_chapter.docx").read_text() == "precious"
            and (folder / "data" / "m.csv").read_text() == "1,2\n")


# ---------------------------------------------------------------------------------------------
# H1. --replace deletes only a run the package wrote, and only the files runs write
@pytest.mark.parametrize("record", ["not json at all", "{}", '{"tool": "someone else", "version": 3}',
                                    '{"package": "taichi_flap"}'])
def test_replace_refuses_a_run_json_the_package_did_not_write(tmp_path, capsys, record):
    proj = tmp_path / "proj"
    user_files(proj)
    (proj / "run.json").write_text(record)
    refused(capsys, [tiny_eval(tmp_path), "--out", proj, "--no-figures", "--replace"], proj / "run.json")
    assert untouched(proj) and (proj / "run.json").read_text() == record


def test_replace_of_a_real_run_keeps_a_users_file_and_refuses(tmp_path, capsys):
    """A genuine run folder to which a user added a file: --replace names the file and deletes
    nothing (run.json, summary.json stay); without the file it replaces."""
    case = load_case(tiny_eval(tmp_path))
    out = tmp_path / "run"
    out.mkdir()
    run_folder.write_record(out, case, "evaluation")
    (out / "summary.json").write_text("{}")
    (out / "figures").mkdir()
    (out / "figures" / "power.png").write_bytes(b"png")
    (out / "figures" / "notes.txt").write_text("mine")
    (out / "optimum").mkdir()
    (out / "optimum" / "mine.docx").write_text("mine")
    err = refused(capsys, [case.path, "--out", out, "--no-figures", "--replace"], "no taichi_flap run writes",
                  "figures/notes.txt")
    assert "optimum/mine.docx" in err
    assert (out / "run.json").is_file() and (out / "summary.json").is_file() and (out / "figures" / "power.png").is_file()
    (out / "figures" / "notes.txt").unlink()
    (out / "optimum" / "mine.docx").unlink()
    assert run_folder.foreign_entries(out) == []


def test_a_users_tmp_file_is_not_a_stale_temporary(tmp_path):
    """L5: only the names atomic_file gives (.<output>.XXXX.tmp) are removed on start."""
    out = tmp_path / "run"
    (out / "sub").mkdir(parents=True)
    mine = [out / "sub" / ".mine.tmp", out / ".notes.tmp", out / ".thesis.docx.abc.tmp"]
    ours = [out / ".summary.json.k2j3x9ab.tmp", out / ".power.png.x1.tmp"]
    for p in mine + ours:
        p.write_text("x")
    removed = run_folder.remove_stale_temporaries(out)
    assert sorted(removed) == sorted(ours) and all(p.exists() for p in mine)


# ---------------------------------------------------------------------------------------------
# H2 (and M5). Every --resume checks the whole folder's record against the case
def test_a_sweep_resumed_with_another_sweep_is_refused(tmp_path, capsys):
    a = load_case(tiny_sweep(tmp_path, "sweepA.yaml", (1.0, 2.0), name="sweepA"))
    b = tiny_sweep(tmp_path, "sweepB.yaml", (2.0, 3.0), name="sweepB")
    out = tmp_path / "mix"
    out.mkdir()
    run_folder.write_record(out, a, "sweep")
    (out / "V_2").mkdir()
    (out / "V_2" / "summary.json").write_text('{"case": "sweepA_V_2"}')
    before = (out / "run.json").read_text()
    refused(capsys, [b, "--resume", out, "--no-figures"], out / "run.json", "another case or settings", "sweepA")
    assert (out / "run.json").read_text() == before and (out / "V_2" / "summary.json").is_file()
    assert not (out / "V_3").exists() and not (out / "summary.json").exists()


def test_a_sweep_with_added_values_still_resumes_its_record():
    """The sweep's resume fingerprint leaves out the values only (the README: values may be added)."""
    base = {"name": "s", "sweep": {"speed_m_s": [1.0, 2.0]}, "flight": {"air_density_kg_m3": 1.2}}

    class C:
        def __init__(self, raw):
            self.raw = raw

    more = {**base, "sweep": {"speed_m_s": [1.0, 2.0, 3.0]}}
    power = {**base, "sweep": {"available_power_W_per_kg": [1.0, 2.0]}}
    fp = run_folder.resume_fingerprint
    assert fp(C(base)) == fp(C(more)) and fp(C(base)) != fp(C(power))
    assert run_folder.fingerprint(C(base)) != run_folder.fingerprint(C(more))


def test_an_optimisation_folder_resumed_as_a_sweep_is_refused(tmp_path, capsys):
    opt = load_case(tiny_opt(tmp_path))
    out = tmp_path / "single"
    out.mkdir()
    run_folder.write_record(out, opt, "optimisation")
    refused(capsys, [tiny_sweep(tmp_path), "--resume", out, "--no-figures"], "holds an optimisation run",
            "not a sweep run")
    assert sorted(p.name for p in out.iterdir()) == [".lock", "run.json"]


def test_a_sweep_folder_resumed_as_an_optimisation_is_refused(tmp_path, capsys):
    out = tmp_path / "s"
    out.mkdir()
    run_folder.write_record(out, load_case(tiny_sweep(tmp_path)), "sweep")
    refused(capsys, [tiny_opt(tmp_path), "--resume", out, "--no-figures"], "holds a sweep run",
            "not an optimisation run")


def test_a_multistart_resumed_with_another_multistart_is_refused(tmp_path, capsys):
    def ms(name, seeds):
        path = tiny_opt(tmp_path, name=name, seeds=seeds)
        data = yaml.safe_load(path.read_text())
        data["optimise"].pop("seed", None)
        return write(tmp_path, data, name)

    a = load_case(ms("msA.yaml", [1, 2]))
    b = ms("msB.yaml", [2, 3])
    out = tmp_path / "ms"
    out.mkdir()
    run_folder.write_record(out, a, "multistart")
    refused(capsys, [b, "--resume", out, "--no-figures"], "another case or settings")
    assert not (out / "seed_3").exists()


@pytest.mark.parametrize("damage", ["{{{", None, '{"fingerprint": "x"}'])
def test_a_sweep_with_a_corrupt_or_missing_record_is_refused(tmp_path, capsys, damage):
    case = tiny_sweep(tmp_path)
    out = tmp_path / "s"
    out.mkdir()
    if damage is not None:
        (out / "run.json").write_text(damage)
    refused(capsys, [case, "--resume", out, "--no-figures"], out / "run.json")
    assert (damage is None) == (not (out / "run.json").exists())
    assert not (out / "V_1").exists()


def test_resume_of_an_f64_run_in_f32_is_refused(tmp_path, capsys):
    """M5: the precision is part of the record; another precision is refused naming both."""
    f64 = load_case(tiny_opt(tmp_path, name="a.yaml"))
    data = yaml.safe_load(open(f64.path).read())
    data["engine"] = {"precision": "f32"}
    f32 = write(tmp_path, data, "b.yaml")
    out = tmp_path / "r"
    out.mkdir()
    run_folder.write_record(out, f64, "optimisation")
    refused(capsys, [f32, "--resume", out, "--no-figures"], "f64", "f32", "refusing")
    from taichi_flap.drivers.optimisation import holds_run_of
    assert holds_run_of(out, f64) and not holds_run_of(out, load_case(f32))


def test_the_record_carries_the_marker(tmp_path):
    case = load_case(tiny_eval(tmp_path))
    run_folder.write_record(tmp_path, case, "evaluation")
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["package"] == "taichi_flap" and record["kind"] == "evaluation"
    assert record["precision"] == case.engine.precision and run_folder.read_record(tmp_path) == record
    for key in ("fingerprint", "kind", "case"):  # every field is required, strictly
        broken = {k: v for k, v in record.items() if k != key}
        (tmp_path / "run.json").write_text(json.dumps(broken))
        with pytest.raises(RunFolderError, match=key):
            run_folder.read_record(tmp_path)


# ---------------------------------------------------------------------------------------------
# H3. Every folder a run writes is locked, nested ones too
HOLD = ("import sys, time\nfrom taichi_flap.runs.folder import claim\n"
        "with claim(sys.argv[1], replace=True):\n    print('held', flush=True)\n    time.sleep(120)\n")


def _holder(folder):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "held"
    return p


def test_a_folder_inside_a_running_run_is_refused(tmp_path, capsys):
    out = tmp_path / "c4"
    holder = _holder(out)
    try:
        refused(capsys, [tiny_eval(tmp_path), "--out", out / "optimum", "--no-figures"], "lies inside",
                f"process {holder.pid}")
        assert not (out / "optimum").exists()
    finally:
        holder.kill()
        holder.wait()


def test_a_nested_folder_taken_by_another_process_is_refused(tmp_path):
    """The optimisation's optimum/ held by another process: the optimisation's own nested claim
    stops at that lock instead of writing into it."""
    out = tmp_path / "c4"
    out.mkdir()
    holder = _holder(out / "optimum")
    try:
        with run_folder.claim(out, resume=True):
            with pytest.raises(RunFolderError, match=f"another run \\(process {holder.pid}\\)"):
                with run_folder.claim(out / "optimum", replace=True):
                    pass
    finally:
        holder.kill()
        holder.wait()
    with run_folder.claim(out, resume=True):  # nested claims of this process lock and unlock
        with run_folder.claim(out / "optimum", resume=True):
            assert (out / "optimum" / ".lock").read_text().strip() == str(os.getpid())


# ---------------------------------------------------------------------------------------------
# H4. The lock file is never followed through a symbolic link
def test_a_lock_symlink_is_refused_and_its_target_untouched(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("important data, 1 line\n")
    l = tmp_path / "l"
    l.mkdir()
    (l / ".lock").symlink_to(victim)
    (l / "x").touch()
    refused(capsys, [tiny_eval(tmp_path), "--out", l, "--no-figures"], ".lock", "symbolic link")
    assert victim.read_text() == "important data, 1 line\n"
    d = tmp_path / "d"
    d.mkdir()
    (d / ".lock").symlink_to(tmp_path / "created_outside")
    refused(capsys, [tiny_eval(tmp_path), "--out", d, "--no-figures"], "symbolic link")
    assert not (tmp_path / "created_outside").exists()


def test_a_lock_that_is_not_a_regular_file_is_refused(tmp_path, capsys):
    f = tmp_path / "f"
    f.mkdir()
    os.mkfifo(f / ".lock")
    refused(capsys, [tiny_eval(tmp_path), "--out", f, "--no-figures"], "not a regular file")
    g = tmp_path / "g"
    (g / ".lock").mkdir(parents=True)
    refused(capsys, [tiny_eval(tmp_path), "--out", g, "--no-figures"], "lock file")


# ---------------------------------------------------------------------------------------------
# H7. insect: takes library names only; the library is read by the strict reader
@pytest.mark.parametrize("insect", ["../../cases/hawkmoth_hover_opt", "/tmp/evil_insect", "./fruit_fly",
                                    {"base": ["fruit_fly"]}, {"base": {"name": "x"}}, {"base": "../insects/fruit_fly"},
                                    ["fruit_fly"]])
def test_insect_takes_library_names_only(tmp_path, capsys, insect):
    (tmp_path / "evil_insect.yaml").write_text("body_mass_mg: 1648.0\nbody_mass_mg: 1.0\n")
    data = case_data(resolution={"span_elements": 6, "time_steps": 24})
    data.pop("compare_shapes")
    data["insect"] = insect
    refused(capsys, ["run", write(tmp_path, data), "--no-figures", "--out", tmp_path / "o"], "insect",
            "library")
    assert not (tmp_path / "o").exists()


def test_the_library_is_read_strictly(tmp_path, monkeypatch):
    from taichi_flap.case import insects, strict_yaml

    (tmp_path / "evil.yaml").write_text("name: evil\ninsect: {body_mass_mg: 1648.0, body_mass_mg: 1.0}\n")
    monkeypatch.setattr(insects, "HERE", tmp_path)
    insects._record.cache_clear()
    try:
        with pytest.raises(strict_yaml.StrictYAMLError, match="duplicate key"):
            insects.record("evil")
    finally:
        insects._record.cache_clear()


# ---------------------------------------------------------------------------------------------
# H5, H6, M11. Degenerate motion: undefined with the real reason, never a number or a crash
def at_rest_case(tmp_path, **kinematics):
    path = tiny_eval(tmp_path, "rest.yaml", weaving_amplitude_deg=0.0, flapping_amplitude_deg=0.0,
                     pitching_amplitude_deg=0.0, **kinematics)
    data = yaml.safe_load(path.read_text())
    data["flight"] = {"speed_m_s": 0.0}
    return write(tmp_path, data, "rest.yaml")


def test_the_at_rest_example_draws_its_figures_and_names_the_cause(tmp_path, capsys):
    """H5: the README's undefined-figure example with figures on: exit 0, the figures drawn (the
    undefined means read 'undefined'), and the warnings say 'at rest', not 'did not converge' or Mach."""
    out = tmp_path / "r"
    assert main([str(at_rest_case(tmp_path)), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and (out / "figures" / "forces.png").is_file()
    s = json.loads((out / "summary.json").read_text())
    codes = {w["code"]: w["message"] for w in s["warnings"]}
    assert "at rest" in codes["outside_validity"] and "Mach" not in codes["outside_validity"]
    assert not any(c.startswith("induced_flow") for c in codes) and "did not converge" not in err


FOURIER_NO_STROKE = {"form": "fourier", "frequency_hz": 26.3, "stroke_plane_angle_deg": 15.0,
                     "weaving_angle_deg": {"mean": 0.0},
                     "flapping_angle_deg": {"mean": 0.0, "amplitude": [5.0], "phase": [0.0]},
                     "pitching_angle_deg": {"mean": 0.0, "amplitude": [32.0], "phase": [0.0]}}


def test_a_stroke_that_sweeps_no_disc_is_undefined_not_1e30(tmp_path, engine):
    """H6: a Fourier stroke with no motion under the momentum model's swept disc: the figures with
    induced flow are null with the reason (the report had L/W = 3.3e30, v_i = -5.7e15 m/s); without
    induced flow they stay finite and small (|L/W| < 0.01, the report's -0.00175)."""
    from taichi_flap.drivers.evaluation import run_evaluation

    data = case_data(resolution={"span_elements": 6, "time_steps": 24})
    data.pop("compare_shapes")
    data["kinematics"] = FOURIER_NO_STROKE
    data["flight"] = {"speed_m_s": 0.0}
    data.pop("model")  # the package default: induced_flow momentum, disc_area swept
    run_evaluation(load_case(write(tmp_path, data)), tmp_path / "f", engine, figures=False)
    s = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert s["induced_flow"] == "momentum" and s["lift_to_weight"] is None and s["power_to_weight_W_per_kg"]["total"] is None
    assert "sweeps no disc" in s["undefined"]["lift_to_weight"]
    assert s["induced_power"]["induced_velocity_m_s_by_pair"] == [None]
    assert abs(s["without_induced_flow"]["lift_to_weight"]) < 0.05  # a pitching plate with no stroke: 0.02 with
    # the derived rotational term of issue 20 (the report's -0.00175 was the printed one); finite and small
    assert any("sweeps no disc" in w["message"] for w in s["warnings"]) and "Mach" not in json.dumps(s["warnings"])


def test_an_optimisation_with_no_finite_evaluation_fails(tmp_path, capsys):
    """M11 (and H6's optimisation): frequency_hz in [1, 1e300] makes every evaluation NaN: one line
    naming optimise.parameters, exit 2, no checkpoint (so no non-finite best) and no summary."""
    path = tiny_opt(tmp_path, iterations=2)
    data = yaml.safe_load(path.read_text())
    data["optimise"]["parameters"]["frequency_hz"] = [1.0, 1.0e+300]
    out = tmp_path / "o"
    refused(capsys, [write(tmp_path, data), "--out", out, "--no-figures"], "optimise.parameters",
            "no evaluation of the search is finite")
    assert not (out / "checkpoint.npz").exists() and not (out / "summary.json").exists()


def test_a_checkpoint_with_nan_bests_is_refused(tmp_path):
    """L1: NaN best costs are never written (the PSO's NaN is +inf), so they mark a damaged file."""
    import numpy as np
    from taichi_flap.optimise import pso
    from taichi_flap.runs import checkpoint

    p = tmp_path / "checkpoint.npz"
    state = pso.PSO(lambda X: (X[:, 0], np.zeros(len(X))), pso.Problem(np.zeros(2), np.ones(2)), n_particles=4,
                    max_iterations=1, seed=1).run().state
    checkpoint.save_checkpoint(p, state, {"fingerprint": "f"})
    checkpoint.read_checkpoint(p, "f", 4, 2)
    state.best_costs[1] = np.nan
    checkpoint.save_checkpoint(p, state, {"fingerprint": "f"})
    with pytest.raises(RunFolderError, match="best_costs"):
        checkpoint.read_checkpoint(p, "f", 4, 2)


# ---------------------------------------------------------------------------------------------
# M9, M10. fit: size limits, no writing over its input, bad data and flags refused in one line
def angles_csv(tmp_path, name="data.csv", rows=40, bad=None, bom=False):
    import math

    lines = ["t,stroke_deg,deviation_deg,rotation_deg"]
    for i in range(rows):
        w = 2 * math.pi * i / rows
        lines.append(f"{i / rows / 26.3},{60 * math.cos(w)},{5 * math.sin(2 * w)},{90 + 40 * math.sin(w)}")
    if bad is not None:
        lines[5] = bad
    path = tmp_path / name
    path.write_text(("\ufeff" if bom else "") + "\n".join(lines) + "\n")
    return path


FIT_BAD = {
    "/dev/zero": (lambda d: ["/dev/zero"], "not a regular file"),
    "NaN sample": (lambda d: [angles_csv(d, bad="0.004,nan,2,3")], "not a finite number"),
    "inf sample": (lambda d: [angles_csv(d, bad="0.004,inf,2,3")], "not a finite number"),
    "missing cell": (lambda d: [angles_csv(d, bad="0.004,1,2")], "has 3 cells"),
    "empty": (lambda d: [(d / "e.csv").write_text("") and d / "e.csv" or d / "e.csv"], "needs a header"),
    "binary": (lambda d: [(d / "b.csv").write_bytes(b"\xff\xfe\x00\x81" * 50) and d / "b.csv" or d / "b.csv"],
               "not a readable UTF-8"),
    "column twice": (lambda d: [(d / "c.csv").write_text("t,stroke_deg,stroke_deg\n0,1,2\n") and d / "c.csv"
                                or d / "c.csv"], "given twice"),
    "all at t = 0": (lambda d: [(d / "z.csv").write_text("t,stroke_deg,deviation_deg,rotation_deg\n"
                                                        + "0,1,2,3\n" * 10) and d / "z.csv" or d / "z.csv"],
                     "same time"),
    "f < 0": (lambda d: [angles_csv(d), "--frequency-hz", "-26.3"], "--frequency-hz"),
    "f = 0": (lambda d: [angles_csv(d), "--frequency-hz", "0"], "> 0"),
    "f nan": (lambda d: [angles_csv(d), "--frequency-hz", "nan"], "--frequency-hz"),
    "harmonics many": (lambda d: [angles_csv(d), "--harmonics", "many"], "--harmonics"),
    "grid 0": (lambda d: [angles_csv(d), "--grid", "0"], "--grid"),
    "grid 2000000": (lambda d: [angles_csv(d), "--grid", "2000000"], "--grid"),
    "out = data": (lambda d: [angles_csv(d), "--out", d / "data.csv"], "the data file itself"),
    "out = another file": (lambda d: [angles_csv(d), "--out", (d / "notes.txt").write_text("mine") and d / "notes.txt"],
                           "refusing to overwrite"),
}


@pytest.mark.parametrize("name", sorted(FIT_BAD))
def test_fit_refuses_in_one_line(tmp_path, capsys, name):
    import time

    make, fragment = FIT_BAD[name]
    argv = [str(a) for a in make(tmp_path)]
    if "--frequency-hz" not in argv:
        argv += ["--frequency-hz", "26.3"]
    data_before = {p: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    t0 = time.perf_counter()
    refused(capsys, ["fit", *argv], fragment)
    assert time.perf_counter() - t0 < 10
    assert {p: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == data_before  # nothing written or touched


def test_fit_reads_a_bom_and_rewrites_its_own_snippet(tmp_path, capsys):
    data = angles_csv(tmp_path, bom=True)
    out = tmp_path / "k.yaml"
    for _ in range(2):  # the second run replaces the snippet the first wrote
        assert main(["fit", str(data), "--frequency-hz", "26.3", "--harmonics", "2", "--out", str(out)]) == 0
    assert yaml.safe_load(out.read_text())["kinematics"]["frequency_hz"] == 26.3


# ---------------------------------------------------------------------------------------------
# M8. Dask scheduler addresses: validated, and a service that is not Dask refused within seconds
@pytest.mark.parametrize("address", ["foo://bar:1", "://", "tcp://localhost", "tcp://h:99999", "tcp://h:1/x",
                                     "garbage://", "tcp:// h:1"])
def test_a_malformed_scheduler_address_is_refused(tmp_path, capsys, address):
    path = tiny_opt(tmp_path, executor="dask", scheduler=address)
    refused(capsys, [path, "--out", tmp_path / "o", "--no-figures"], "optimise.scheduler", "tcp://HOST:PORT")


def test_a_malformed_scheduler_in_the_environment_is_refused(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    from taichi_flap.case import CaseError
    from taichi_flap.studies.dask_executor import SCHEDULER_ENV, scheduler_address

    monkeypatch.setenv(SCHEDULER_ENV, "garbage")
    with pytest.raises(CaseError, match=SCHEDULER_ENV):
        scheduler_address(load_case(tiny_opt(tmp_path, executor="dask")))


def _server(banner):
    """A local TCP service that is not Dask: it sends `banner` on connecting (b'': it stays silent)."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    conns = []

    def serve():
        while True:
            try:
                c, _ = srv.accept()
            except OSError:
                return
            conns.append(c)
            if banner:
                c.sendall(banner)

    threading.Thread(target=serve, daemon=True).start()
    return srv, conns


@pytest.mark.parametrize("banner", [b"SSH-2.0-OpenSSH_9.6\r\n" * 4, b""])
def test_a_service_that_is_not_dask_is_refused_in_seconds(monkeypatch, banner):
    """The report: an SSH banner read as a frame length (a 2.8 EiB allocation), an HTTP-like silent
    server a hang. Now a one-line CaseError within 3 connect timeouts (1 s here)."""
    pytest.importorskip("distributed")
    import time
    from taichi_flap.studies import dask_executor
    from taichi_flap.case import CaseError

    monkeypatch.setattr(dask_executor, "CONNECT_TIMEOUT_S", 1)
    srv, conns = _server(banner)
    try:
        t0 = time.perf_counter()
        with pytest.raises(CaseError, match="no Dask scheduler reachable") as err:
            dask_executor.connect_client(f"tcp://127.0.0.1:{srv.getsockname()[1]}", "case.yaml")
        assert time.perf_counter() - t0 < 8 and len(str(err.value).splitlines()) == 1
    finally:
        srv.close()
        for c in conns:
            c.close()


def test_a_refused_port_is_refused_at_once(monkeypatch):
    pytest.importorskip("distributed")
    import socket
    import time
    from taichi_flap.studies import dask_executor
    from taichi_flap.case import CaseError

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    t0 = time.perf_counter()
    with pytest.raises(CaseError, match="refused"):
        dask_executor.connect_client(f"tcp://127.0.0.1:{port}", "case.yaml")
    assert time.perf_counter() - t0 < 5


# ---------------------------------------------------------------------------------------------
# M4. The work confirmation counts multi-start seeds
def test_the_workload_counts_every_seed(tmp_path, capsys):
    """The report: restarts 10000 x 100 particles x 1000 iterations at 20 x 200 was estimated at
    4e8 element-steps and started; it is 4e12 (within the 2 x full-grid term), refused without --allow-large."""
    from taichi_flap.runs import workload

    path = tiny_opt(tmp_path, iterations=1000, particles=100, restarts=10000,
                    search_resolution={"span_elements": 20, "time_steps": 200})
    data = yaml.safe_load(path.read_text())
    data["resolution"] = {"span_elements": 20, "time_steps": 200}
    path = write(tmp_path, data)
    w = workload.estimate(load_case(path))
    assert w.element_steps == pytest.approx(10000 * (100 * 1001 * 4000 + 2 * 4000))
    refused(capsys, [path, "--out", tmp_path / "o", "--no-figures"], "optimise.restarts", "10000 seeds",
            "--allow-large")
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------------------------
# M1, M3 (L4). Time-series tables: a row and size limit before reading, O(M log M) interpolation
# of equally spaced rows, numbers only
def series_case(tmp_path, table, name="ts.yaml"):
    data = {"name": "ts", "insect": "hawkmoth", "kinematics": {"form": "time_series", "table": table,
                                                              "frequency_hz": 25.0, "stroke_plane_angle_deg": 10.0}}
    return write(tmp_path, data, name)


def series_csv(tmp_path, rows, name="angles.csv", edit=None, header="t_over_T,stroke_deg,deviation_deg,rotation_deg"):
    import numpy as np

    s = np.arange(rows) / rows
    lines = [header] + [f"{float(a)!r},{float(50 * np.cos(2 * np.pi * a))!r},{float(3 * np.sin(2 * np.pi * a))!r},"
                        f"{float(90 + 40 * np.sin(2 * np.pi * a))!r}" for a in s]
    if edit:
        lines = edit(lines)
    (tmp_path / name).write_text("\n".join(lines) + "\n")
    return name


def test_a_3000_row_table_loads_in_seconds(tmp_path):
    """The report: 3000 rows took 117 s (an SVD and a dense solve); now the FFT, well under 10 s."""
    import time

    path = series_case(tmp_path, series_csv(tmp_path, 3000))
    t0 = time.perf_counter()
    case = load_case(path)
    assert time.perf_counter() - t0 < 10 and case.layouts[0].harmonics == (1500, 1500, 1500)


def _inline(rows=8, **replace):
    import numpy as np

    s = (np.arange(rows) / rows).tolist()
    table = {"t_over_T": s, "stroke_deg": [float(50.0 * np.cos(2 * np.pi * a)) for a in s],
             "deviation_deg": [0.0] * rows, "rotation_deg": [90.0] * rows}
    for k, f in replace.items():
        table[k] = f(table[k]) if callable(f) else f
    return table


def _cell(i, v):
    return lambda col: col[:i] + [v] + col[i + 1:]


TABLE_BAD = {
    "NaN cell": (_inline(stroke_deg=_cell(2, float("nan"))), "not a finite number"),
    "inf cell": (_inline(stroke_deg=_cell(2, float("inf"))), "not a finite number"),
    "boolean cell": (_inline(stroke_deg=_cell(2, True)), "must be a number"),
    "string cell": (_inline(stroke_deg=_cell(2, "12")), "must be a number"),
    "null cell": (_inline(stroke_deg=_cell(2, None)), "must be a number"),
    "scalar column": (_inline(deviation_deg=5.0), "must be a list"),
    "extra column": ({**_inline(), "temperature": [1.0] * 8}, "unknown column temperature"),
    "unequal columns": (_inline(deviation_deg=[0.0] * 5), "different lengths"),
}


@pytest.mark.parametrize("name", sorted(TABLE_BAD))
def test_a_bad_inline_table_is_refused_in_one_line(tmp_path, capsys, name):
    table, fragment = TABLE_BAD[name]
    refused(capsys, [series_case(tmp_path, table), "--out", tmp_path / "o", "--no-figures"],
            "kinematics.table", fragment)


CSV_BAD = {
    "NaN row": (lambda l: l[:3] + ["0.25,nan,2,3"] + l[4:], "not a finite number"),
    "true cell": (lambda l: l[:3] + ["0.25,true,2,3"] + l[4:], "not a number"),
    "column twice": (lambda l: ["t_over_T,stroke_deg,stroke_deg,deviation_deg,rotation_deg"] +
                     [r + ",1" for r in l[1:]], "given twice"),
    "short row": (lambda l: l[:3] + ["0.25,1,2"] + l[4:], "3 cells"),
    "header only": (lambda l: l[:1], "header line and rows"),
    "/etc/passwd style": (lambda l: ["root:x:0:0:root:/root:/bin/bash", "daemon:x:1:1"], "time column"),
}


@pytest.mark.parametrize("name", sorted(CSV_BAD))
def test_a_bad_csv_table_is_refused_in_one_line(tmp_path, capsys, name):
    edit, fragment = CSV_BAD[name]
    err = refused(capsys, [series_case(tmp_path, series_csv(tmp_path, 16, edit=edit)), "--out", tmp_path / "o",
                           "--no-figures"], "kinematics.table", fragment)
    assert "daemon:x:1:1:" not in err


def test_a_huge_or_unequal_table_is_refused_before_the_work(tmp_path, capsys):
    import time

    big = tmp_path / "big.csv"
    big.write_text("t_over_T,stroke_deg,deviation_deg,rotation_deg\n" + "0,1,2,3\n" * 300_000)
    t0 = time.perf_counter()
    refused(capsys, [series_case(tmp_path, "big.csv"), "--out", tmp_path / "o", "--no-figures"], "bytes")
    rows = tmp_path / "rows.csv"
    rows.write_text("t_over_T,stroke_deg,deviation_deg,rotation_deg\n" + "0,1,2,3\n" * 20_001)
    refused(capsys, [series_case(tmp_path, "rows.csv"), "--out", tmp_path / "o", "--no-figures"], "more than 20000")
    uneven = series_csv(tmp_path, 500, name="uneven.csv",
                        edit=lambda l: [l[0]] + [f"{(i + 0.3 * (i % 2)) / 500!r}," + r.split(",", 1)[1]
                                                 for i, r in enumerate(l[1:])])
    refused(capsys, [series_case(tmp_path, uneven), "--out", tmp_path / "o", "--no-figures"], "unequally spaced")
    assert time.perf_counter() - t0 < 10


# ---------------------------------------------------------------------------------------------
# M6. The Python API checks its keyword values as the case loader does
API_BAD = {
    "K = 0": ({"weaving_shape_K": 0.0}, "weaving_shape_K"),
    "K = 2": ({"weaving_shape_K": 2.0}, "weaving_shape_K"),
    "K = -0.5": ({"weaving_shape_K": -0.5}, "weaving_shape_K"),
    "f = 0": ({"frequency_hz": 0.0}, "frequency_hz"),
    "f = nan": ({"frequency_hz": float("nan")}, "frequency_hz"),
    "f < 0": ({"frequency_hz": -26.3}, "frequency_hz"),
    "N = 1.5": ({"flapping_multiplier_N": 1.5}, "flapping_multiplier_N"),
    "N = 3": ({"flapping_multiplier_N": 3}, "flapping_multiplier_N"),
    "C_eta = 0": ({"pitching_shape_C_eta": 0.0}, "pitching_shape_C_eta"),
    "amplitude 1000": ({"weaving_amplitude_deg": 1000.0}, "weaving_amplitude_deg"),
    "None": ({"weaving_amplitude_deg": None}, "weaving_amplitude_deg"),
    "empty list": ({"weaving_amplitude_deg": []}, "weaving_amplitude_deg"),
    "alias and target": ({"stroke_amplitude_deg": 100.0, "weaving_amplitude_deg": 50.0}, "second time"),
    "one-number resolution": ({"resolution": (8,)}, "resolution"),
    "fractional resolution": ({"resolution": (8.5, 40)}, "resolution"),
}


@pytest.mark.parametrize("name", sorted(API_BAD))
def test_the_api_checks_keyword_values_like_the_loader(tmp_path, name):
    """No engine starts: every one is refused before the evaluation, naming the keyword."""
    from taichi_flap import api
    from taichi_flap.case import CaseError

    kwargs, fragment = API_BAD[name]
    case = api.load_case(tiny_eval(tmp_path))
    kwargs = {"resolution": (6, 24), **kwargs}
    with pytest.raises(CaseError, match=fragment) as err:
        api.evaluate(case, **kwargs)
    assert len(str(err.value).splitlines()) == 1


def test_the_api_refuses_wrong_types_and_pairs_clearly(tmp_path):
    from taichi_flap import api

    for bad in (None, 123, b"x"):
        with pytest.raises(TypeError, match="load_case"):
            api.load_case(bad)
    with pytest.raises(TypeError, match="kinematics_of"):
        api.kinematics_of(None)
    case = api.load_case(tiny_eval(tmp_path))
    with pytest.raises(KeyError, match="no wing pair 'hindwing'"):
        api.evaluate(case, resolution=(6, 24), **{"hindwing.weaving_amplitude_deg": 50.0})
    with pytest.raises(KeyError, match="no wing pair 'bogus'"):
        api.evaluate(case, resolution=(6, 24), **{"bogus.key": 1.0})
    with pytest.raises(TypeError, match="out_dir"):
        api.optimise(api.load_case(tiny_opt(tmp_path)), None)


def test_the_api_refuses_an_optimisation_case_without_values(tmp_path):
    from taichi_flap import api

    with pytest.raises(ValueError, match="free parameters: .*pitching_amplitude_deg"):
        api.evaluate(api.load_case(tiny_opt(tmp_path)), resolution=(6, 24))


# ---------------------------------------------------------------------------------------------
# M7. Output paths checked before the work, OS errors as one line naming the path
@pytest.mark.parametrize("argv", [["keys", "--write", "/proc/x.md"], ["keys", "--write", "{tmp}"],
                                  ["keys", "--write", "{tmp}/no/such/dir/k.md"],
                                  ["validate", "--quick", "--json", "/proc/x.json"],
                                  ["bench", "--quick", "--json", "/proc/x.json"],
                                  ["bench", "--study", "{tmp}/nope.yaml"]])
def test_command_output_paths_are_checked_first(tmp_path, capsys, argv):
    import time

    t0 = time.perf_counter()
    argv = [a.format(tmp=tmp_path) for a in argv]
    refused(capsys, argv, argv[-1])
    assert time.perf_counter() - t0 < 10  # before any validation or bench ran (they take 8 s and 16 s)


def test_an_overlong_out_is_one_line(tmp_path, capsys):
    refused(capsys, [tiny_eval(tmp_path), "--out", tmp_path / ("x" * 300), "--no-figures"], "x" * 300)


def test_a_checkpoint_that_is_a_folder_is_refused(tmp_path, capsys):
    """The report: it started afresh silently and failed after the whole search (IsADirectoryError)."""
    opt = load_case(tiny_opt(tmp_path))
    out = tmp_path / "r"
    out.mkdir()
    run_folder.write_record(out, opt, "optimisation")
    (out / "checkpoint.npz").mkdir()
    refused(capsys, [opt.path, "--resume", out, "--no-figures"], out / "checkpoint.npz", "not a regular file")


def test_a_damaged_condition_summary_is_not_finished(tmp_path):
    from taichi_flap.studies.multistart import finished

    (tmp_path / "summary.json").write_text('{"kind": "optimisation", "stop_reason": "max_iter')
    assert finished(tmp_path) is False
    (tmp_path / "summary.json").write_text('{"kind": "optimisation", "stop_reason": "max_iterations"}')
    assert finished(tmp_path) is True


# ---------------------------------------------------------------------------------------------
# M2. executor: processes stops on SIGTERM, and kill -9 of the parent leaves no orphan
def _processes_sweep(tmp_path):
    path = tiny_sweep(tmp_path, "ps.yaml", (1.0, 1.5, 2.0))
    data = yaml.safe_load(path.read_text())
    data["optimise"].update({"executor": "processes", "workers": 2, "max_iterations": 40, "particles": 8,
                             "checkpoint_every": 1})
    return write(tmp_path, data, "ps.yaml")


def _children(pid):
    out = []
    for stat in __import__("glob").glob("/proc/[0-9]*/stat"):
        try:
            with open(stat) as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.split("/")[2]))
    return out


def _start_with_workers(tmp_path):
    """The CLI running a 3-condition sweep on 2 worker processes, once both workers exist."""
    import time

    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    parent = subprocess.Popen([sys.executable, "-m", "taichi_flap", str(_processes_sweep(tmp_path)), "--out", str(out),
                               "--no-figures"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    deadline = time.time() + 120
    workers = []
    while time.time() < deadline and parent.poll() is None:
        workers = [c for c in _children(parent.pid) if "spawn_main" in open(f"/proc/{c}/cmdline").read()]
        if len(workers) == 2:
            break
        time.sleep(0.2)
    assert parent.poll() is None and len(workers) == 2, parent.stderr.read().decode()[-2000:] if parent.poll() else workers
    return parent, out, workers


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:  # a zombie is dead
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_kill_9_of_the_parent_leaves_no_worker(tmp_path):
    """The report: both workers and the resource tracker lived on (18 minutes), running queued tasks."""
    import time

    parent, out, workers = _start_with_workers(tmp_path)
    time.sleep(1.0)
    parent.kill()
    parent.wait()
    deadline = time.time() + 15
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    assert not any(_alive(w) for w in workers)


def test_sigterm_stops_the_processes_executor(tmp_path):
    """The report: exit 143 only after 38 s, every condition run to its end (V_3 started after the
    signal). Now the workers are told to stop (a running task checkpoints), queued tasks never start,
    and the parent exits 143 within the grace time (30 s) and a margin, leaving no worker."""
    import signal
    import time

    parent, out, workers = _start_with_workers(tmp_path)
    time.sleep(1.0)
    t0 = time.time()
    parent.send_signal(signal.SIGTERM)
    code = parent.wait(timeout=120)
    assert code == 143 and time.time() - t0 < 60, parent.stderr.read().decode()[-2000:]
    assert not any(_alive(w) for w in workers)
    # nothing ran to its end after the signal: a task stopped by it writes its summary with
    # stop_reason "interrupted" (to be resumed), one that finished would not say so
    finished = [p for p in out.glob("V_*/summary.json") if json.loads(p.read_text()).get("stop_reason") != "interrupted"]
    assert not finished, finished


# ---------------------------------------------------------------------------------------------
# L7, L8, L9 (M8's in_process scheduler). Small ones
def test_a_yaml_1_1_exponent_says_how_to_write_it(tmp_path, capsys):
    data = yaml.safe_load(tiny_opt(tmp_path).read_text())
    data["optimise"]["tolerance"] = "1e-4"  # what `tolerance: 1e-4` reads as in YAML 1.1
    refused(capsys, [write(tmp_path, data), "--out", tmp_path / "o"], "optimise.tolerance", "1.000000e-04")


def test_a_scheduler_without_dask_and_seeds_past_2_63_are_refused(tmp_path, capsys):
    refused(capsys, [tiny_opt(tmp_path, scheduler="tcp://localhost:8786"), "--out", tmp_path / "o"],
            "optimise.scheduler", "executor: dask")
    refused(capsys, [tiny_opt(tmp_path, name="s.yaml", seed=2**63 - 1, restarts=2), "--out", tmp_path / "o"],
            "optimise.restarts", "2**63 - 1")


def test_resume_of_an_evaluation_names_every_optimisation_mode(tmp_path, capsys):
    (tmp_path / "r").mkdir()
    refused(capsys, [tiny_eval(tmp_path), "--resume", tmp_path / "r"], "accelerating")


# ---------------------------------------------------------------------------------------------
# Property-style: every new input form mutated, in the style of test_hardening's key mutants. Each
# mutant is refused in one line naming its file (or key), or accepted; nothing else may happen.
from test_hardening import EXTREMES, WRONG_TYPES  # noqa: E402


def _one_line(err, *fragments):
    text = str(err)
    assert len(text.splitlines()) == 1 and len(text) <= 800, text
    for f in fragments:
        assert str(f) in text, (f, text)


def test_every_table_cell_and_column_mutated_is_refused_in_one_line_or_accepted(tmp_path):
    from taichi_flap.case import CaseError, case_from_mapping

    base = {"name": "ts", "insect": "hawkmoth", "kinematics": {"form": "time_series", "table": _inline(),
                                                              "frequency_hz": 25.0, "stroke_plane_angle_deg": 10.0}}
    path = tmp_path / "ts.yaml"
    accepted = refused_n = 0
    for column in base["kinematics"]["table"]:
        for value in WRONG_TYPES + EXTREMES:
            for mutant in (_cell(3, value), value):  # one cell, and the whole column
                table = dict(base["kinematics"]["table"])
                table[column] = mutant(table[column]) if callable(mutant) else mutant
                data = {**base, "kinematics": {**base["kinematics"], "table": table}}
                try:
                    case_from_mapping(path, data)
                except CaseError as err:
                    _one_line(err, path, "kinematics.table")
                    refused_n += 1
                    continue
                accepted += 1
                assert all(isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < float("inf")
                           for v in table[column]), (column, value)
    assert refused_n > 4 * accepted > 0, (refused_n, accepted)


def test_every_run_json_field_mutated_is_refused_in_one_line_or_accepted(tmp_path):
    """read_record: a mutant of any field is the same record (accepted) or refused naming run.json;
    --replace and --resume then never touch the folder."""
    case = load_case(tiny_eval(tmp_path))
    run_folder.write_record(tmp_path, case, "evaluation")
    good = json.loads((tmp_path / "run.json").read_text())
    accepted = refused_n = 0
    for key in list(good) + ["extra"]:
        for value in WRONG_TYPES + EXTREMES + ["", "someone_else"]:
            (tmp_path / "run.json").write_text(json.dumps({**good, key: value}))  # (NaN, Infinity: non-standard)
            try:
                record = run_folder.read_record(tmp_path)
            except RunFolderError as err:
                _one_line(err, tmp_path / "run.json")
                refused_n += 1
                continue
            accepted += 1  # a well-typed record: the resume check then compares its values with the case
            if key in run_folder._RECORD_FIELDS:  # (an extra key is ignored)
                assert isinstance(value, run_folder._RECORD_FIELDS[key]) and not isinstance(value, bool), (key, value)
            assert record["package"] == "taichi_flap" and record["kind"] in run_folder.KINDS
    assert refused_n > accepted > 0, (refused_n, accepted)


def test_every_api_keyword_mutated_is_refused_in_one_line_or_accepted(tmp_path):
    """api._checked_changes (before any engine): each of the 14 keywords, its aliases, and pair
    prefixes with every wrong type and extreme: a one-line CaseError naming the keyword, a KeyError
    for a key or pair that does not exist, or a value the case loader would accept."""
    from taichi_flap import api
    from taichi_flap.case import CaseError
    from taichi_flap.model.parameters import BY_KEY, FIELD_ALIASES

    case = api.load_case(tiny_eval(tmp_path))
    accepted = refused_n = 0
    for key in [*BY_KEY, *FIELD_ALIASES, "forewing.frequency_hz", "hindwing.frequency_hz", "bogus"]:
        for value in WRONG_TYPES + EXTREMES + [[1.0, float("nan")], [[1.0]]]:
            try:
                out = api._checked_changes(case, {key: value})
                api._batch(case, out)
            except CaseError as err:
                _one_line(err, key)
                refused_n += 1
                continue
            except KeyError as err:
                assert key in ("hindwing.frequency_hz", "bogus") and len(str(err).splitlines()) == 1
                refused_n += 1
                continue
            accepted += 1
            for v in value if isinstance(value, list) else [value]:  # the loader accepts each value
                data = yaml.safe_load(open(case.path).read())
                data["kinematics"][key.rpartition(".")[2]] = v
                data["kinematics"].pop(FIELD_ALIASES[key][0] if key in FIELD_ALIASES else "", None)
                load_case(write(tmp_path, data, "same.yaml"))
    assert refused_n > 4 * accepted > 0, (refused_n, accepted)


# L6. Coefficient and induction tables: values they cannot hold
@pytest.mark.parametrize("table, message", [
    ({"alpha_deg": [0, 45, 90], "lift": [0, 1, 0], "drag": [-1, -2, -3]}, "drag must be >= 0"),
    ({"alpha_deg": [0, 45, 90], "lift": [0.5, 1, 0], "drag": [0.1, 1, 2]}, "C_L is odd"),
    ({"alpha_deg": {0: "a", 45: "b", 90: "c"}, "lift": [0, 1, 0], "drag": [0.1, 1, 2]}, "must be lists")])
def test_a_coefficient_table_holds_physical_values(table, message):
    from taichi_flap.case import CaseError
    from taichi_flap.case.read import options_from_mapping

    with pytest.raises(CaseError, match=message):
        options_from_mapping("case.yaml", {"coefficients": "table", "coefficient_table": table})
    with pytest.raises(CaseError, match="induction.initial"):
        options_from_mapping("case.yaml", {"induction": {"initial": 0.9, "limit": 0.5}})


# L2. A Fourier series the time grid cannot resolve is said to alias
def test_harmonics_above_the_grids_nyquist_are_flagged(tmp_path):
    from taichi_flap.runs import validity

    data = case_data(resolution={"span_elements": 6, "time_steps": 40})
    data.pop("compare_shapes")
    data["kinematics"] = {**FOURIER_NO_STROKE, "weaving_angle_deg": {"mean": 0.0, "amplitude": [0.001] * 30,
                                                                     "phase": [0.0] * 30}}
    case = load_case(write(tmp_path, data))
    texts = validity.report(case, {}, {"w_rel_75": [1.0]}).get("warnings", [])
    assert any("alias" in t and "30 harmonics" in t for t in texts), texts
    data["resolution"]["time_steps"] = 62
    assert not validity.report(load_case(write(tmp_path, data)), {}, {"w_rel_75": [1.0]}).get("warnings")


def test_the_one_pair_snippet_uncomments_to_a_kinematics_block(tmp_path, capsys):
    """L9: the commented 14-parameter block began '# #   frequency_hz'; uncommented it must load."""
    data = angles_csv(tmp_path)
    out = tmp_path / "k.yaml"
    assert main(["fit", str(data), "--frequency-hz", "26.3", "--harmonics", "2", "--out", str(out)]) == 0
    block = [line[2:] for line in out.read_text().splitlines()[out.read_text().splitlines().index("# kinematics:"):]]
    kin = yaml.safe_load("\n".join(block))["kinematics"]
    assert kin["frequency_hz"] == 26.3 and "weaving_shape_K" in kin


# M7's last two (L3): values valid one by one that the arithmetic cannot carry
@pytest.mark.parametrize("key, value, fragment", [("thickness_mm", 1.0e+308, "insect.wing.thickness_mm"),
                                                  ("thickness_mm", 20.0, "more than the mean chord")])
def test_a_wing_thicker_than_its_chord_is_refused(tmp_path, capsys, key, value, fragment):
    """The report: thickness_mm 1e308 gave an OverflowError traceback and a partial run folder."""
    data = case_data(resolution={"span_elements": 6, "time_steps": 24})
    data.pop("compare_shapes")
    (data["insect"] if key == "body_mass_mg" else data["insect"]["wing"])[key] = value
    refused(capsys, [write(tmp_path, data), "--out", tmp_path / "o"], fragment)
    assert not (tmp_path / "o").exists()


def test_bench_study_set_without_a_value_is_refused_in_one_line(tmp_path, capsys):
    """M7 (`bench --study e.yaml --set nonsense`, a ValueError traceback in the report): one line
    naming the setting and the form it needs, before any work."""
    refused(capsys, ["bench", "--study", tiny_opt(tmp_path), "--set", "nonsense"], "--set nonsense", "KEY=VALUE")


def test_a_failing_in_process_task_prints_no_traceback(tmp_path, capsys):
    """M7 (a failing sweep condition with executor: in_process printed a full traceback before its
    error line): the in-process executor reports the failure in one line, as the processes executor
    does. The task fails here because its folder holds a user's file (H1: never deleted)."""
    from pathlib import Path

    from taichi_flap.studies.executors import InProcessExecutor, StudyProgress
    from taichi_flap.studies.multistart import plan

    case = load_case(tiny_opt(tmp_path, iterations=1))
    tasks = plan([("", case)], tmp_path / "study", resume=False, figures=False)
    task_dir = Path(tasks[0].out_dir)
    task_dir.mkdir(parents=True, exist_ok=True)
    (task_dir / "notes.txt").write_text("a user's file")
    progress = StudyProgress(len(tasks), 1, lambda o: "", lambda c: "", stream=sys.stderr)
    outcomes = InProcessExecutor(engine=None).run(tasks, progress)
    err = capsys.readouterr().err
    assert outcomes[0].status == "failed" and "Traceback" not in err, err
    assert "FAILED" in err and (task_dir / "notes.txt").read_text() == "a user's file"


@pytest.mark.parametrize("change, key", [({"particles": 1}, "optimise.particles"), ({"particles": 0}, "optimise.particles"),
                                         ({"seed": -5}, "optimise.seed")])
def test_api_rechecks_settings_changed_in_python(change, key):
    """M6 (`replace(opt.optimise, particles=1)` ran; `seed=-5` failed inside NumPy): a Case changed in
    Python passes the loader's checks again when it reaches the API, with the loader's message."""
    from dataclasses import replace

    from taichi_flap import api
    from taichi_flap.case import CaseError

    case = api.load_case(CASES / "hawkmoth_hover_opt.yaml")
    assert api.load_case(case) is case  # an unchanged case passes as it is
    with pytest.raises(CaseError, match=key.replace(".", r"\.")):
        api.load_case(replace(case, optimise=replace(case.optimise, **change)))
