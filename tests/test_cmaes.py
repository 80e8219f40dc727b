"""CMA-ES with IPOP restarts as the global phase (`optimise.global_phase: cmaes`, taichi_flap/optimise/cmaes.py):
Deb's rule as its ranking, an analytic constrained problem with an integer, a small engine case through
the polish and its certificate, bit-identical resume after Ctrl-C and kill -9, multi-start, and the
error where pycma is missing."""
import json
import signal
import sys

import numpy as np
import pytest
import yaml

pytest.importorskip("cma")

from taichi_flap.case import CaseError, load_case
from taichi_flap.cli import main
from taichi_flap.drivers.optimisation import run_optimisation
from taichi_flap.optimise import cmaes, pso
from taichi_flap.runs import checkpoint
from taichi_flap.runs.files import read_csv
from conftest import CASES


def small(tmp_path, name="hawkmoth_hover_opt.yaml", **optimise):
    """test_certificate's tiny hover case (8 x 48 search grid, 12 x 80 full grid, the package's model)
    with CMA-ES as its global phase: 16 x (6 + 1) = 112 evaluations, 56 per N."""
    data = yaml.safe_load((CASES / name).read_text())
    data["optimise"].update(max_iterations=6, particles=16, checkpoint_every=2, polish_starts=2,
                            polish_max_iterations=40, polish_budget=50.0, global_phase="cmaes",
                            search_resolution={"span_elements": 8, "time_steps": 48})
    data["optimise"].update(optimise)
    data["resolution"] = {"span_elements": 12, "time_steps": 80}
    data.pop("model", None)
    path = tmp_path / f"{len(list(tmp_path.iterdir()))}_{name}"
    path.write_text(yaml.safe_dump(data))
    return path


# ---------------------------------------------------------------------------------------------
# The optimiser alone
def test_the_fitness_orders_a_population_as_debs_rule():
    """Sorting by deb_fitness is sorting by pso.better: feasible by cost, then infeasible by violation,
    ties equal, a feasible member of infinite cost between the two, whatever the sizes involved."""
    rng = np.random.default_rng(3)
    for trial in range(200):
        m = int(rng.integers(1, 12))
        cost = rng.choice([-1e9, -2.0, 0.0, 1e-300, 3.5, 1e12, np.inf], m) * rng.uniform(0.5, 1.5, m)
        violation = np.where(rng.random(m) < 0.5, 0.0, rng.choice([1e-300, 1e-12, 2.0, 1e30, np.inf], m))
        violation[rng.random(m) < 0.2] = 1e-12  # ties
        seen = float(np.max(cost[(violation == 0) & np.isfinite(cost)], initial=-np.inf))
        f = cmaes.deb_fitness(cost, violation, seen)
        assert np.all(np.isfinite(f))
        for i in range(m):
            for j in range(m):
                assert (f[i] < f[j]) == bool(pso.better(cost[i], violation[i], cost[j], violation[j])), (trial, i, j)


def analytic(X):
    """min (x0 - 0.8)^2 + (x1 - 0.8)^2 + (x2 - 0.3)^2 + 0.05 (N - 2)^2 s.t. x0 + x1 <= 1 (active) and
    x2 <= 0.9 (inactive), N in {1, 2, 3}, x in [0, 1]^2 x [-1, 1]: the optimum (0.5, 0.5, 0.3, 2), 0.18."""
    cost = (X[:, 0] - 0.8) ** 2 + (X[:, 1] - 0.8) ** 2 + (X[:, 2] - 0.3) ** 2 + 0.05 * (X[:, 3] - 2) ** 2
    violation = np.maximum(0.0, X[:, 0] + X[:, 1] - 1.0) + np.maximum(0.0, X[:, 2] - 0.9)
    return cost, violation


PROBLEM = pso.Problem([0.0, 0.0, -1.0, 1.0], [1.0, 1.0, 1.0, 3.0], integers={3: (1, 2, 3)})


def test_cmaes_with_debs_rule_finds_the_known_constrained_optimum():
    calls = []

    def objective(X):
        calls.append(X.shape[0])
        return analytic(X)

    result = cmaes.CMAES(objective, PROBLEM, max_evaluations=9000, seed=4).run()
    assert result.feasible and result.best_position[3] == 2
    assert np.allclose(result.best_position[:3], [0.5, 0.5, 0.3], atol=2e-3)
    assert result.best_cost == pytest.approx(0.18, abs=1e-5)
    assert result.evaluations == sum(calls) <= 9000
    runs = cmaes.runs_summary(result.state)
    assert [r["budget"] for r in runs] == [3000, 3000, 3000]  # split evenly over N = 1, 2, 3
    assert all(r["evaluations"] <= r["budget"] for r in runs)
    assert all(r["restarts"] >= 1 for r in runs)  # IPOP restarted each ...
    assert all(r["stopped_by"] and all(isinstance(e, list) and e for e in r["stopped_by"]) for r in runs)
    popsizes = set(calls)  # ... with the populations of all three in each batch, doubling
    assert max(popsizes) >= 2 * min(popsizes)
    # the archive holds each run's best points, labelled by integer value and restart
    state = result.state
    assert set(state.archive_group.tolist()) == {0, 1, 2}
    assert set(zip(state.archive_group.tolist(), state.archive_attempt.tolist())) == {
        (k, a) for k, r in enumerate(runs) for a in range(r["restarts"] + 1)}
    assert np.all(state.archive_positions[:, 3] == np.array([1, 2, 3])[state.archive_group])
    # the same seed: the same search; NumPy's global random state is left as it was
    np.random.seed(11)
    before = np.random.get_state()[1].copy()
    again = cmaes.CMAES(analytic, PROBLEM, max_evaluations=9000, seed=4).run()
    assert np.array_equal(np.random.get_state()[1], before)
    assert np.array_equal(again.best_position, result.best_position) and np.array_equal(again.history_cost,
                                                                                        result.history_cost)


def test_an_interrupted_search_resumes_bit_identically_from_its_checkpoint_file(tmp_path):
    """Ctrl-C inside a batch, after restarts and before others: the checkpoint file (pycma's pickled
    strategies with their random states) resumes to the uninterrupted search, bit for bit."""
    made = {}  # restarts made by each iteration
    full = cmaes.CMAES(analytic, PROBLEM, max_evaluations=6000, seed=2, checkpoint_every=1,
                       on_checkpoint=lambda st: made.setdefault(st.iteration, int(st.restarts.sum()))).run()
    total = int(full.state.restarts.sum())
    assert total >= 3
    stop = next(t for t in sorted(made) if 1 <= made[t] < total and made[t] != made[t - 1]) + 3

    path = tmp_path / "checkpoint.npz"
    calls = {"n": 0}

    def interrupting(X):
        calls["n"] += 1
        if calls["n"] == stop + 2:  # inside batch stop + 1
            raise KeyboardInterrupt
        return analytic(X)

    cut = cmaes.CMAES(interrupting, PROBLEM, max_evaluations=6000, seed=2, checkpoint_every=7,
                      on_checkpoint=checkpoint.writer(path, lambda: {"fingerprint": "x"})).run()
    assert cut.interrupted and cut.iterations == stop
    assert 1 <= cut.state.restarts.sum() < total  # after restarts and before others
    state = checkpoint.load_checkpoint(path)
    assert isinstance(state, cmaes.CMAState) and state.iteration == cut.iterations
    np.random.seed(5)  # whatever the caller's global random state
    resumed = cmaes.CMAES(analytic, PROBLEM, max_evaluations=6000, seed=2).run(state)
    assert resumed.stop_reason == full.stop_reason and resumed.evaluations == full.evaluations
    assert np.array_equal(resumed.best_position, full.best_position)
    for name in ("history_cost", "history_violation", "history_feasible_fraction", "archive_positions",
                 "archive_costs", "restarts", "spent"):
        assert np.array_equal(getattr(resumed.state, name), getattr(full.state, name)), name
    with pytest.raises(ValueError, match="another budget"):
        cmaes.CMAES(analytic, PROBLEM, max_evaluations=6001, seed=2).run(state)
    # a checkpoint of another pycma, or whose runs do not unpickle, is refused naming the file
    from dataclasses import replace

    from taichi_flap.runs.folder import RunFolderError
    assert checkpoint.read_cmaes_checkpoint(path, "x", 4)[0].iteration == state.iteration
    for damaged, message in ((replace(state, cma_version="0.0"), "pycma 0.0"),
                             (replace(state, runs_blob=state.runs_blob[:-9]), "do not read back")):
        checkpoint.save_checkpoint(path, damaged, {"fingerprint": "x"})
        with pytest.raises(RunFolderError, match=message) as err:
            checkpoint.read_cmaes_checkpoint(path, "x", 4)
        assert str(path) in str(err.value)


# ---------------------------------------------------------------------------------------------
# The global phase of a case
def test_a_small_engine_case_ends_feasible_with_the_cmaes_certificate(tmp_path, engine):
    s = run_optimisation(load_case(small(tmp_path, polish_budget=10.0)), tmp_path / "run", engine, figures=False)
    assert s["global_phase"] == "cmaes" and "islands" not in s
    cert = s["certificate"]
    assert cert["optimiser"] == "cmaes+slsqp" and cert["global_phase"] == "cmaes"
    assert s["cmaes"]["budget"] == 16 * 7 and s["evaluations"] <= 16 * 7
    assert [r["budget"] for r in s["cmaes"]["runs"]] == [56, 56]
    assert s["cmaes"]["integer_values"] == [{"flapping_multiplier_N": 1}, {"flapping_multiplier_N": 2}]
    assert cert["global_evaluations"] == s["evaluations"] and cert["polish_starts"] >= 1
    assert s["feasible_at_full_resolution"]
    assert cert["certified"] == (cert["reasons"] == [])
    assert ("not_certified" in [w["code"] for w in s["warnings"]]) == (not cert["certified"])
    h = read_csv(tmp_path / "run" / "iteration_history.csv")
    assert list(h["iteration"]) == list(range(s["iterations"] + 1)) and h["evaluations"][-1] == s["evaluations"]
    from test_outputs import documented, sections, summary_names, undocumented  # docs/OUTPUTS.md names them all
    doc = documented()
    names = (sections(doc, "keys of every run") | sections(doc, "keys of every run", "settings")
             | sections(doc, "Evaluation run", "summary.json") | sections(doc, "Optimisation run", "summary.json"))
    assert undocumented(summary_names(tmp_path / "run"), names) == []


def test_ctrl_c_and_kill_9_then_resume_give_the_uninterrupted_result(tmp_path, engine, monkeypatch, capsys):
    """Ctrl-C inside an engine call of the search (in process), kill -9 inside the search (another
    process, the CLI), and Ctrl-C inside the polish: --resume ends at the uninterrupted run's optimum,
    evaluations, history and certificate, bit for bit."""
    from test_hardening import _stop_inside_the_search
    from test_optimisation import interrupt_at_call

    path = small(tmp_path, max_iterations=40, polish_budget=1.5)  # 16 x 41 = 656 evaluations: 29 batches of 2 x 11
    case = load_case(path)
    a = run_optimisation(case, tmp_path / "a", engine, figures=False)
    assert a["iterations"] > 20

    real = interrupt_at_call(monkeypatch, engine, 9)  # inside batch 8 (iterations 0..7 done)
    c = run_optimisation(case, tmp_path / "c", engine, figures=False)
    assert c["stop_reason"] == "interrupted" and c["iterations"] == 7
    monkeypatch.setattr(engine, "evaluate", real)
    polish_cut = interrupt_at_call(monkeypatch, engine, a["iterations"] + 1 + 2 + 15)  # 15 calls into the polish
    p = run_optimisation(case, tmp_path / "p", engine, figures=False)
    assert p["stop_reason"] == "interrupted" and "polish" in p["note"]
    monkeypatch.setattr(engine, "evaluate", polish_cut)

    out = tmp_path / "kill"  # kill -9 wherever batch 15 is at
    rc, _ = _stop_inside_the_search(path, out, signal.SIGKILL, 15)
    assert rc == -signal.SIGKILL

    d = run_optimisation(case, tmp_path / "c", engine, resume=True, figures=False)
    q = run_optimisation(case, tmp_path / "p", engine, resume=True, figures=False)
    assert main([str(path), "--resume", str(out), "--no-figures"]) == 0, capsys.readouterr().err
    e = json.loads((out / "summary.json").read_text())
    for resumed, folder in ((d, tmp_path / "c"), (q, tmp_path / "p"), (e, out)):
        assert resumed["optimum_kinematics"] == a["optimum_kinematics"], folder
        assert resumed["evaluations"] == a["evaluations"] and resumed["search_grid"] == a["search_grid"]
        assert resumed["cmaes"]["runs"] == a["cmaes"]["runs"]
        assert resumed["certificate"]["kkt"] == a["certificate"]["kkt"]
        assert resumed["certificate"]["polish_evaluations"] == a["certificate"]["polish_evaluations"]
        assert resumed["power_to_weight_W_per_kg"] == a["power_to_weight_W_per_kg"]
        ha, hd = read_csv(tmp_path / "a" / "iteration_history.csv"), read_csv(folder / "iteration_history.csv")
        for k in ("iteration", "evaluations", "best_cost", "best_violation", "best_lift_to_weight",
                  "feasible_fraction"):
            assert np.array_equal(ha[k], hd[k]), (folder, k)


def test_multi_start_runs_each_seed_with_cmaes(tmp_path, capsys):
    path = small(tmp_path, polish=False, max_iterations=2, restarts=2)  # seeds 1 (the case's seed) and 2
    out = tmp_path / "multi"
    assert main([str(path), "--out", str(out), "--no-figures"]) == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert [r["seed"] for r in s["runs"]] == [1, 2]
    assert [r["optimiser"] for r in s["runs"]] == ["cmaes", "cmaes"]
    seeds = [json.loads(f.read_text()) for f in sorted(out.glob("seed_*/summary.json"))]
    assert len(seeds) == 2 and all(x["global_phase"] == "cmaes" for x in seeds)
    assert seeds[0]["optimum_kinematics"] != seeds[1]["optimum_kinematics"]  # independent searches


def test_cmaes_without_pycma_names_the_key_the_file_and_the_install(tmp_path, monkeypatch):
    path = small(tmp_path)
    monkeypatch.setitem(sys.modules, "cma", None)  # `import cma` raises ImportError
    with pytest.raises(CaseError) as err:
        load_case(path)
    message = str(err.value)
    assert str(path) in message and "optimise.global_phase" in message and "pip install cma" in message
    with pytest.raises(ImportError, match="pip install cma"):
        cmaes.require_cma()


def test_swarm_only_keys_are_refused_with_cmaes(tmp_path):
    with pytest.raises(CaseError, match="optimise.islands.*particle swarm"):
        load_case(small(tmp_path, islands=4))
    with pytest.raises(CaseError, match="optimise.swarm_stop.*particle swarm"):
        load_case(small(tmp_path, swarm_stop="global_best"))


def test_the_default_global_phase_is_the_swarm_unchanged(tmp_path, engine):
    """No global_phase: the swarm; global_phase: pso gives the same numbers, bit for bit."""
    data = yaml.safe_load(small(tmp_path, polish=False).read_text())
    del data["optimise"]["global_phase"]
    (tmp_path / "default.yaml").write_text(yaml.safe_dump(data))
    data["optimise"]["global_phase"] = "pso"
    (tmp_path / "pso.yaml").write_text(yaml.safe_dump(data))
    a = run_optimisation(load_case(tmp_path / "default.yaml"), tmp_path / "a", engine, figures=False)
    b = run_optimisation(load_case(tmp_path / "pso.yaml"), tmp_path / "b", engine, figures=False)
    assert a["global_phase"] == b["global_phase"] == "pso" and a["certificate"]["optimiser"] == "pso_thesis"
    assert a["optimum_kinematics"] == b["optimum_kinematics"] and a["search_grid"] == b["search_grid"]
    assert a["evaluations"] == b["evaluations"] == 16 * 7
