"""The polish after the swarm on a small engine case: summary.json's certificate, the warning of an
uncertified run, and a resume after an interruption inside the polish."""
import numpy as np
import pytest
import yaml

pytest.importorskip("scipy")

from taichi_flap.case import load_case
from taichi_flap.case.settings import ISLANDS_WITH_POLISH, MIN_ISLAND_PARTICLES
from taichi_flap.drivers.optimisation import run_optimisation
from taichi_flap.optimise.certificate import FEASIBILITY_TOLERANCE, KKT_TOLERANCE
from conftest import CASES


def small(tmp_path, name="hawkmoth_hover_opt.yaml", **optimise):
    data = yaml.safe_load((CASES / name).read_text())
    data["optimise"].update(max_iterations=6, particles=16, checkpoint_every=2, polish_starts=2,
                            polish_max_iterations=40, polish_budget=50.0, search_resolution={"span_elements": 8, "time_steps": 48})
    data["optimise"].update(optimise)
    data["resolution"] = {"span_elements": 12, "time_steps": 80}
    data.pop("model", None)  # the package's induced-flow model (momentum), as the done-when measures
    path = tmp_path / f"{len(list(tmp_path.iterdir()))}_{name}"
    path.write_text(yaml.safe_dump(data))
    return load_case(path)


def full_grid_cost(s):
    return s["power_to_weight_W_per_kg"]["total"]


@pytest.fixture(scope="module")
def thesis_and_polished(tmp_path_factory, engine):
    tmp = tmp_path_factory.mktemp("cert")
    thesis = run_optimisation(small(tmp, polish=False), tmp / "thesis", engine, figures=False)
    # islands: 8 (the default before 2026-12-23's sixth round, 8 islands of 2 here): this swarm of 16 particles
    # and 6 iterations ends where the final polish certifies; with the default's 2 islands of 8 it ends
    # elsewhere (KKT 3.8e-3): the tests below are about the polish and its certificate, not the swarm
    polished = run_optimisation(small(tmp, islands=8), tmp / "polished", engine, figures=False)
    return thesis, polished


def test_the_default_islands_keep_at_least_seven_particles_each():
    """The default global phase (docs/OPTIMISATION.md, sixth round): ISLANDS_WITH_POLISH (16) islands with
    the polish, fewer where an island would hold under MIN_ISLAND_PARTICLES (7): the hawk-moth hover's
    120 particles make 16 islands, the power curve's reduced 72 make 10, a test's 16 make 2; without the
    polish one ring (the thesis PSO); an explicit `islands` is kept."""
    from dataclasses import replace
    from taichi_flap.case.settings import OptimiseSettings, swarm_islands
    base = OptimiseSettings(fixed={}, bounds={})
    assert ISLANDS_WITH_POLISH == 16 and MIN_ISLAND_PARTICLES == 7 and base.polish
    assert [swarm_islands(base, n) for n in (120, 72, 16, 6)] == [16, 10, 2, 1]
    assert swarm_islands(replace(base, polish=False), 120) == 1
    assert swarm_islands(replace(base, islands=3), 120) == 3


def test_the_default_restarts_and_stop_with_the_polish_and_without():
    """docs/OPTIMISATION.md, tenth round: with the polish an island restarts once its best improved by no
    more than 1 % over the window (RESTART_TOLERANCE_WITH_POLISH) and the swarm stops by the thesis's rule
    on the global best (global_best); without it no restarts (the thesis PSO), and restarts asked for
    with island_restart_window take the swarm's tolerance and wait for every island (every_island);
    explicit keys are kept; the polish's search-grid starts use forward differences."""
    from dataclasses import replace
    from taichi_flap.case.settings import (RESTART_TOLERANCE_WITH_POLISH, SWARM_STOP_WITH_POLISH, OptimiseSettings,
                                           swarm_restarts, swarm_stop_rule)
    base = OptimiseSettings(fixed={}, bounds={})
    assert RESTART_TOLERANCE_WITH_POLISH == 1e-2 and SWARM_STOP_WITH_POLISH == "global_best"
    assert swarm_restarts(base) == (base.window, 1e-2) and swarm_stop_rule(base) == "global_best"
    plain = replace(base, polish=False)
    assert swarm_restarts(plain) == (None, base.tolerance)
    asked = replace(plain, island_restart_window=20)
    assert swarm_restarts(asked) == (20, base.tolerance) and swarm_stop_rule(asked) == "every_island"
    kept = replace(base, island_restart_tolerance=1e-4, swarm_stop="every_island")
    assert swarm_restarts(kept) == (base.window, 1e-4) and swarm_stop_rule(kept) == "every_island"
    assert base.polish_differences == "forward"


def test_the_polished_optimum_is_feasible_and_not_worse_than_the_swarms(thesis_and_polished):
    thesis, polished = thesis_and_polished
    cert = polished["certificate"]
    assert cert["optimiser"] == "pso+slsqp" and cert["polish_starts"] >= 1
    assert cert["islands"] == polished["islands"] == 8  # as the fixture asks
    assert cert["evaluations"] == polished["evaluations"] + cert["polish_evaluations"]
    assert cert["grid"] == {"span_elements": 12, "time_steps": 80}
    assert polished["feasible_at_full_resolution"]
    if thesis["feasible_at_full_resolution"]:
        assert full_grid_cost(polished) <= full_grid_cost(thesis) * (1 + 1e-9)
    assert cert["objective"] == pytest.approx(full_grid_cost(polished), rel=1e-9)
    assert set(cert["kkt"]) == {"stationarity", "stationarity_twice_the_step", "complementarity", "feasibility",
                                "tolerance", "feasibility_tolerance"}
    assert np.isfinite(cert["kkt"]["stationarity_twice_the_step"])
    assert set(cert["finite_difference_steps"]) == set(cert["gradient"])  # one step per continuous parameter
    assert all(0 < h <= cert["finite_difference_step"] for h in cert["finite_difference_steps"].values())
    lift = cert["multipliers"]["L/W >= L_min"]
    assert lift["unit"] == "W/kg per L/W" and lift["multiplier"] >= 0
    assert cert["certified"] == (cert["reasons"] == [])
    codes = [w["code"] for w in polished["warnings"]]
    assert ("not_certified" in codes) == (not cert["certified"])


# Was xfail(strict) until 2026-12-23: with the thesis forms the tiny case's final polish stopped at a KKT
# residual of 0.013-0.016; with the default robofly_deinduced coefficients and the final polish keeping
# only strictly feasible points (polish.py), it certifies (KKT residual below the 1e-3 tolerance).
def test_the_polished_optimum_is_certified_below_the_documented_tolerance(thesis_and_polished):
    """The final (full-grid) polish converges past the KKT tolerance: the residuals themselves are
    checked against the documented numbers (docs/OPTIMISATION.md: 1e-3, 1e-6), not only the flag."""
    _, polished = thesis_and_polished
    cert = polished["certificate"]
    assert KKT_TOLERANCE == 1e-3 and FEASIBILITY_TOLERANCE == 1e-6  # as documented
    assert cert["kkt"]["tolerance"] == 1e-3 and cert["kkt"]["feasibility_tolerance"] == 1e-6
    assert cert["kkt"]["stationarity"] <= 1e-3
    assert cert["kkt"]["complementarity"] <= 1e-3
    assert cert["kkt"]["feasibility"] <= 1e-6
    assert cert["certified"] and cert["reasons"] == []
    assert "not_certified" not in [w["code"] for w in polished["warnings"]]
    assert polished["feasible_at_full_resolution"]


def test_the_thesis_pso_is_flagged_as_not_certified(thesis_and_polished):
    thesis, _ = thesis_and_polished
    assert thesis["certificate"]["optimiser"] == "pso_thesis" and not thesis["certificate"]["certified"]
    assert thesis["certificate"]["islands"] == thesis["islands"] == 1  # the thesis's one ring, as printed
    [w] = [w for w in thesis["warnings"] if w["code"] == "not_certified"]
    assert "polish" in w["message"]


def test_interrupted_in_the_polish_resumes_to_the_same_optimum(tmp_path, engine, monkeypatch, thesis_and_polished):
    _, polished = thesis_and_polished
    case = small(tmp_path, islands=8)  # as the fixture's polished run
    calls = {"n": 0}
    real = engine.evaluate

    def interrupting(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 7 + 1 + 20:  # 7 swarm batches (the initial one + 6 iterations), then the polish
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(engine, "evaluate", interrupting)
    c = run_optimisation(case, tmp_path / "c", engine, figures=False)
    assert c["stop_reason"] == "interrupted" and "polish" in c["note"]
    monkeypatch.setattr(engine, "evaluate", real)
    d = run_optimisation(case, tmp_path / "c", engine, resume=True, figures=False)
    assert d["optimum_kinematics"] == polished["optimum_kinematics"]
    assert d["certificate"]["kkt"] == polished["certificate"]["kkt"]
    assert d["certificate"]["polish_evaluations"] == polished["certificate"]["polish_evaluations"]
    assert full_grid_cost(d) == full_grid_cost(polished)


def test_polish_starts_come_from_every_island_in_turn():
    """With islands, the polish's starts are the swarm's best, then each island's best distinct personal
    bests in turn; with one ring, the best distinct ones whatever their island."""
    from taichi_flap.drivers.optimisation import polish_starts
    from taichi_flap.optimise import pso

    problem = pso.Problem([0.0, 0.0], [1.0, 1.0])
    positions = np.array([[0.1, 0.1], [0.3, 0.3], [0.5, 0.5], [0.7, 0.7],  # island 0: costs 1..4
                          [0.2, 0.9], [0.4, 0.9], [0.6, 0.9], [0.8, 0.9]])  # island 1: costs 10..13
    costs = np.array([1.0, 2.0, 3.0, 4.0, 10.0, 11.0, 12.0, 13.0])
    n = len(costs)
    state = pso.SwarmState(positions=positions, velocities=np.zeros_like(positions), best_positions=positions,
                           best_costs=costs, best_violations=np.zeros(n), neighbour_best=np.arange(n),
                           global_best_position=positions[0], global_best_cost=1.0, global_best_violation=0.0,
                           iteration=0, evaluations=n, history_cost=np.ones(1), history_violation=np.zeros(1),
                           history_feasible_fraction=np.ones(1), rng_state={})
    result = pso.Result(best_position=positions[0], best_cost=1.0, best_violation=0.0, feasible=True, iterations=0,
                        evaluations=n, stop_reason="max_iterations", history_cost=np.ones(1),
                        history_violation=np.zeros(1), history_feasible_fraction=np.ones(1), wall_time=0.0,
                        state=state)
    one_ring = [costs[np.flatnonzero((positions == s).all(axis=1))[0]] for s in polish_starts(result, problem, 4)]
    assert one_ring == [1.0, 2.0, 3.0, 4.0]
    two = [costs[np.flatnonzero((positions == s).all(axis=1))[0]] for s in polish_starts(result, problem, 4, 2)]
    assert two == [1.0, 10.0, 2.0, 11.0]


def test_polish_starts_take_the_archive_of_restarted_islands_best_search_first():
    """With island restarts the searches are the islands' live attempts and their archived ones: the
    starts are the swarm's best, then each search's best distinct points in turn, the searches ordered
    by their best (here island 1's archived attempt 0, then island 0's live attempt, island 0's archived
    attempt, island 1's live attempt)."""
    from taichi_flap.drivers.optimisation import polish_starts
    from taichi_flap.optimise import pso

    problem = pso.Problem([0.0, 0.0], [1.0, 1.0])
    live = np.array([[0.1, 0.1], [0.3, 0.3], [0.2, 0.9], [0.4, 0.9]])  # island 0: 3, 4; island 1: 30, 31
    live_costs = np.array([3.0, 4.0, 30.0, 31.0])
    archive = np.array([[0.6, 0.1], [0.8, 0.1], [0.6, 0.6], [0.8, 0.6]])  # island 0, attempt 0: 20, 21
    archive_costs = np.array([20.0, 21.0, 1.0, 2.0])  # island 1, attempt 0: 1, 2 (the global best)
    n = 4
    state = pso.SwarmState(positions=live, velocities=np.zeros_like(live), best_positions=live,
                           best_costs=live_costs, best_violations=np.zeros(n), neighbour_best=np.arange(n),
                           global_best_position=archive[2], global_best_cost=1.0, global_best_violation=0.0,
                           iteration=9, evaluations=40, history_cost=np.ones(10), history_violation=np.zeros(10),
                           history_feasible_fraction=np.ones(10), rng_state={},
                           island_history_cost=np.ones((10, 2)), island_history_violation=np.zeros((10, 2)),
                           island_attempt_start=np.array([5, 6]), island_restarts=np.array([1, 1]),
                           island_done=np.zeros(2, dtype=bool), reference=np.array([1.0, 0.0, 3.0]),
                           archive_positions=archive, archive_costs=archive_costs, archive_violations=np.zeros(4),
                           archive_island=np.array([0, 0, 1, 1]), archive_attempt=np.array([0, 0, 0, 0]))
    result = pso.Result(best_position=archive[2], best_cost=1.0, best_violation=0.0, feasible=True, iterations=9,
                        evaluations=40, stop_reason="tolerance", history_cost=np.ones(10),
                        history_violation=np.zeros(10), history_feasible_fraction=np.ones(10), wall_time=0.0,
                        state=state)
    points = np.concatenate([live, archive])
    costs = np.concatenate([live_costs, archive_costs])

    def cost_of(starts):
        return [costs[np.flatnonzero((points == s).all(axis=1))[0]] for s in starts]

    assert cost_of(polish_starts(result, problem, 8, 2)) == [1.0, 3.0, 20.0, 30.0, 2.0, 4.0, 21.0, 31.0]
    assert cost_of(polish_starts(result, problem, 3, 2)) == [1.0, 3.0, 20.0]


def test_default_polish_starts_take_every_search_best_at_least_eight_at_most_sixteen():
    """polish_starts None (the default since issue 19's eighth round): one start per search, so that every
    island's best is polished, and never fewer than MIN_POLISH_STARTS (8). Here 12 islands of 2 particles:
    12 starts, each island's best (the better of its two) once; 3 islands: 8 starts (each island's best,
    then their seconds, then the remaining distinct points). Fails if the default falls back to 8 for many
    searches (seed 1 of the hawk-moth hover then missed the best basin: docs/OPTIMISATION.md). At most
    MAX_POLISH_STARTS (16, the tenth round): 24 islands of one particle give the 16 best searches' bests."""
    from taichi_flap.case.settings import MAX_POLISH_STARTS, MIN_POLISH_STARTS
    from taichi_flap.drivers.optimisation import polish_starts
    from taichi_flap.optimise import pso

    rng = np.random.default_rng(7)
    problem = pso.Problem([0.0, 0.0], [1.0, 1.0])
    n = 24
    positions = np.array([(0.05 + 0.15 * i, 0.05 + 0.2 * j) for i in range(6) for j in range(4)])  # all distinct
    costs = rng.permutation(np.arange(1.0, n + 1.0))
    state = pso.SwarmState(positions=positions, velocities=np.zeros_like(positions), best_positions=positions,
                           best_costs=costs, best_violations=np.zeros(n), neighbour_best=np.arange(n),
                           global_best_position=positions[np.argmin(costs)], global_best_cost=1.0,
                           global_best_violation=0.0, iteration=0, evaluations=n, history_cost=np.ones(1),
                           history_violation=np.zeros(1), history_feasible_fraction=np.ones(1), rng_state={})
    result = pso.Result(best_position=positions[np.argmin(costs)], best_cost=1.0, best_violation=0.0, feasible=True,
                        iterations=0, evaluations=n, stop_reason="max_iterations", history_cost=np.ones(1),
                        history_violation=np.zeros(1), history_feasible_fraction=np.ones(1), wall_time=0.0,
                        state=state)

    def cost_of(starts):
        return [costs[np.flatnonzero((positions == s).all(axis=1))[0]] for s in starts]

    twelve = cost_of(polish_starts(result, problem, None, 12))
    island_best = sorted(costs.reshape(12, 2).min(axis=1))
    assert twelve == island_best  # every island's best once, best island first
    three = cost_of(polish_starts(result, problem, None, 3))
    assert len(three) == MIN_POLISH_STARTS == 8
    assert three[:3] == sorted(costs.reshape(3, 8).min(axis=1))
    many = cost_of(polish_starts(result, problem, None, 24))
    assert MAX_POLISH_STARTS == 16 and many == sorted(costs)[:16]


def test_an_uncertified_polish_names_its_budget_and_a_noise_capped_step():
    """docs/OPTIMISATION.md, tenth round: where the final polish ran out of budget, or the measured
    noise put the step at its cap (the dragonfly with the thesis's induced-flow iteration: noise 7.8e-6,
    step 1e-2, KKT 2.2), summary.json's reasons say so beside the KKT residual; a polish that converged
    at a resolved step adds nothing."""
    from types import SimpleNamespace

    from taichi_flap.case.settings import OptimiseSettings
    from taichi_flap.drivers.optimisation import polish_shortfalls
    from taichi_flap.optimise.polish import STEP_MAX

    settings = OptimiseSettings(fixed={}, bounds={})
    short = polish_shortfalls(settings, SimpleNamespace(message="budget of evaluations spent", step=STEP_MAX,
                                                        noise=7.8e-6))
    assert len(short) == 2
    assert "budget of evaluations spent" in short[0] and "optimise.polish_budget (1.5)" in short[0]
    assert "7.8e-06" in short[1] and "induced_flow: thesis" in short[1]
    assert polish_shortfalls(settings, SimpleNamespace(message="Optimization terminated successfully",
                                                       step=1e-3, noise=1e-12)) == []
