"""Tests of the constriction ring-topology PSO (taichi_flap.optimise.pso; thesis 3.4.2, Eqs. 3-45, 3-46).

Every run is seeded, so each test is deterministic; the budgets and tolerances below were chosen
from measurements over several seeds (quoted in each test) so that a test does not depend on a
lucky seed. The whole file runs in a few seconds on two cores; the Rosenbrock run dominates.
"""
import os
import time

import numpy as np
import pytest

from taichi_flap.optimise import pso
from taichi_flap.optimise.pso import PSO, Problem, SwarmState, better, optimise
from taichi_flap.runs.checkpoint import load_checkpoint, save_checkpoint, writer


# ----------------------------------------------------------------------------------------------
# Test problems (batch objectives: X (n, d) -> cost (n,), violation (n,))
# ----------------------------------------------------------------------------------------------
SHIFT = np.array([1.2, -0.7, 2.5, -3.1, 0.4])


def shifted_sphere(X):
    return np.sum((X - SHIFT) ** 2, axis=1), np.zeros(len(X))


def rosenbrock(X):
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1), np.zeros(len(X))


def disk(X):
    """min x + y  s.t.  x^2 + y^2 <= 1: optimum (-1/sqrt2, -1/sqrt2), f* = -sqrt2, on the constraint."""
    return X[:, 0] + X[:, 1], np.maximum(0.0, X[:, 0] ** 2 + X[:, 1] ** 2 - 1.0)


BALL_CENTRE = np.array([2.0, 2.0, 2.0])


def small_ball(X):
    """min x1 + x2 + x3  s.t.  |x - (2,2,2)| <= 0.5 in [-5, 5]^3. The feasible ball is 0.05 % of the
    box, so the initial swarm is entirely infeasible and Deb's rule must first lead it by the
    violation. Optimum (2 - 0.5/sqrt3)(1,1,1), on the constraint."""
    return X.sum(axis=1), np.maximum(0.0, np.sum((X - BALL_CENTRE) ** 2, axis=1) - 0.25)


def two_basins(X):
    """N in {1, 2}: N = 1 has a local optimum 0.5 at (x, y) = (1, 1), N = 2 the global optimum 0 at (-2, 3)."""
    N, x, y = X.T
    return np.where(N == 2, (x + 2.0) ** 2 + (y - 3.0) ** 2, 0.5 + (x - 1.0) ** 2 + (y - 1.0) ** 2), np.zeros(len(X))


MIXED = Problem(lower=[-3.0, -3.0, -3.0, 1.0], upper=[3.0, 3.0, 3.0, 4.0], integers={3: (1, 2, 4)})


def mixed(X):
    """3 continuous dims, an integer dim in {1, 2, 4} and a constraint: exercises every rule at once."""
    cost = np.sum((X[:, :3] - 0.5) ** 2, axis=1) + (X[:, 3] - 2.0) ** 2
    return cost, np.maximum(0.0, 1.0 - X[:, 0] - X[:, 1])


def plateau(X):
    """Flat bottom: every point within 0.3 of the origin has cost 0.09, so the best cost stops improving."""
    return np.maximum(np.sum(X ** 2, axis=1), 0.09), np.zeros(len(X))


def state_fields_equal(a: SwarmState, b: SwarmState):
    """Bit-for-bit equality of two states (all fields but the informative wall time)."""
    for name in pso.STATE_ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name
    assert a.global_best_cost == b.global_best_cost
    assert a.global_best_violation == b.global_best_violation
    assert (a.iteration, a.evaluations) == (b.iteration, b.evaluations)
    assert a.rng_state == b.rng_state
    assert a.restarts == b.restarts
    if a.restarts:
        for name in pso.RESTART_ARRAYS:
            x, y = getattr(a, name), getattr(b, name)
            assert x.dtype == y.dtype and np.array_equal(x, y), name


def results_equal(a, b):
    assert np.array_equal(a.best_position, b.best_position)
    assert (a.best_cost, a.best_violation, a.feasible) == (b.best_cost, b.best_violation, b.feasible)
    assert (a.iterations, a.evaluations, a.stop_reason) == (b.iterations, b.evaluations, b.stop_reason)
    for name in ("history_cost", "history_violation", "history_feasible_fraction"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    state_fields_equal(a.state, b.state)


# ----------------------------------------------------------------------------------------------
# 1-4: convergence
# ----------------------------------------------------------------------------------------------
def test_shifted_sphere_5d():
    """5-D sphere shifted to SHIFT in [-5, 5]^5, default swarm (10 per dimension = 50) and default
    stopping rule (relative 1e-4 over 50 iterations), budget 1000 iterations. Measured (seeds 0-3):
    stops by tolerance after 689-759 iterations with cost exactly 0.0. Asserted: cost < 1e-12 and
    |x - SHIFT| < 1e-6 (far inside what is reached)."""
    result = optimise(shifted_sphere, Problem([-5.0] * 5, [5.0] * 5), seed=0, max_iterations=1000)
    assert result.stop_reason == "tolerance" and result.iterations < 1000
    assert result.feasible and result.best_violation == 0.0
    assert result.best_cost < 1e-12
    np.testing.assert_allclose(result.best_position, SHIFT, rtol=0, atol=1e-6)
    assert result.evaluations == 50 * (result.iterations + 1)


def test_rosenbrock_10d():
    """10-D Rosenbrock in [-5, 10]^10, swarm 100 (10 per dimension, as in 3.4.2), tolerance rule off,
    budget 12000 iterations (1.2e6 evaluations). The lbest ring spreads information slowly and the
    swarm creeps along the curved valley: measured over seeds 0-7, f < 1e-3 is first reached after
    4713-10957 iterations (seed 0: 9718), so 3000 iterations, as first suggested, are not enough
    (f = 0.02-0.7 there). Asserted: f < 1e-3 and |x - 1| < 0.1 (f < 1e-3 allows ~0.05 along the
    valley); the run takes ~3 s."""
    result = optimise(rosenbrock, Problem([-5.0] * 10, [10.0] * 10), n_particles=100, seed=0,
                      max_iterations=12000, tolerance=None)
    assert result.stop_reason == "max_iterations" and result.iterations == 12000
    assert result.best_cost < 1e-3
    np.testing.assert_allclose(result.best_position, np.ones(10), rtol=0, atol=0.1)
    # the history of the global best never gets worse (Deb's rule, strict replacement)
    assert np.all(np.diff(result.history_cost) <= 0)


@pytest.mark.parametrize("objective, problem, x_opt", [
    (disk, Problem([-2.0, -2.0], [2.0, 2.0]), np.full(2, -np.sqrt(0.5))),
    (small_ball, Problem([-5.0] * 3, [5.0] * 3), BALL_CENTRE - 0.5 / np.sqrt(3.0)),
], ids=["disk", "small_ball"])
def test_optimum_on_an_inequality_constraint(objective, problem, x_opt):
    """Optimum on the constraint boundary, default swarm, tolerance rule off, budget 500 iterations.
    With Deb's rule the swarm approaches a boundary optimum only from the feasible side and then
    creeps along the boundary; measured over seeds 0-5 after 500 iterations: cost error 3e-9..7e-5
    (disk) and 6e-6..6e-5 (ball), position error <= 4.8e-3. Asserted: violation exactly 0,
    cost within 2e-4 of f*, position within 1e-2. For the ball no initial particle is feasible."""
    result = optimise(objective, problem, seed=0, max_iterations=500, tolerance=None)
    f_opt = float(np.sum(x_opt))
    assert result.feasible and result.best_violation == 0.0
    assert f_opt - 1e-12 <= result.best_cost < f_opt + 2e-4
    np.testing.assert_allclose(result.best_position, x_opt, rtol=0, atol=1e-2)
    if objective is small_ball:
        assert result.history_feasible_fraction[0] == 0.0 and result.history_violation[0] > 0


def test_integer_variable_finds_the_right_value():
    """N in {1, 2} (bounds [1, 2]) and (x, y) in [-5, 5]^2; N = 1 holds a local optimum (0.5), only
    N = 2 the global one (0 at (-2, 3)). Default swarm (30), tolerance off, 300 iterations.
    Measured over seeds 0-39: 39 runs find N = 2 and (x, y) to 1e-6 within 155 iterations (seed 2
    converges to the N = 1 basin, as any PSO may). Asserted: N == 2 exactly, (x, y) to 1e-6."""
    problem = Problem([1.0, -5.0, -5.0], [2.0, 5.0, 5.0], integers={0: (1, 2)})
    result = optimise(two_basins, problem, seed=0, max_iterations=300, tolerance=None)
    assert result.best_position[0] == 2.0
    np.testing.assert_allclose(result.best_position[1:], [-2.0, 3.0], rtol=0, atol=1e-6)
    assert result.best_cost < 1e-12
    # personal bests store rounded (allowed) values; the continuous positions need not be
    assert set(np.unique(result.state.best_positions[:, 0])) <= {1.0, 2.0}


# ----------------------------------------------------------------------------------------------
# 5-6: reproducibility and resuming
# ----------------------------------------------------------------------------------------------
def test_same_seed_same_result_different_seed_different_trajectory():
    runs = [optimise(mixed, MIXED, seed=seed, max_iterations=60) for seed in (7, 7, 8)]
    results_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0].state.positions, runs[2].state.positions)
    assert not np.array_equal(runs[0].history_cost, runs[2].history_cost)


@pytest.mark.parametrize("objective, problem, options", [
    (mixed, MIXED, dict(max_iterations=80)),  # ends by max_iterations
    (plateau, Problem([-2.0] * 3, [2.0] * 3), dict(max_iterations=1000, window=30)),  # ends by tolerance
    (mixed, MIXED, dict(max_iterations=80, islands=3)),  # three disjoint rings
    (mixed, MIXED, dict(max_iterations=80, islands=3, restart_window=6)),  # restarts before 17 and after 23
    (plateau, Problem([-2.0] * 3, [2.0] * 3), dict(max_iterations=1000, window=30, islands=2, restart_window=10)),
    (plateau, Problem([-2.0] * 3, [2.0] * 3), dict(max_iterations=1000, window=30, islands=2, restart_window=10,
                                                   restart_tolerance=1e-2, stop_rule="global_best")),  # the defaults
    # with the polish since the tenth round (docs/OPTIMISATION.md)
], ids=["max_iterations", "tolerance", "islands", "restarts", "restarts_tolerance", "restarts_global_best"])
def test_resume_from_checkpoint_is_bit_identical(tmp_path, objective, problem, options):
    """Run A uninterrupted; run B stopped at iteration 17 (its final checkpoint), loaded and
    continued; run C interrupted by a KeyboardInterrupt inside the objective at iteration 23 and
    resumed from the checkpoint written on interruption. B and C must equal A bit for bit:
    positions, velocities, bests, history, evaluation count, RNG state, stop reason."""
    full = PSO(objective, problem, seed=3, **options).run()
    assert full.stop_reason == ("tolerance" if objective is plateau else "max_iterations")
    assert full.iterations > 23
    if "restart_window" in options:  # restarts happen before the resume points and after them
        assert full.state.archive_costs.size > load_checkpoint_after(objective, problem, options, 23, tmp_path) > 0

    # B: stop at 17 (max_iterations), resume with the full budget
    path_b = tmp_path / "b.npz"
    first = PSO(objective, problem, seed=3, **{**options, "max_iterations": 17}, on_checkpoint=writer(path_b)).run()
    assert first.stop_reason == "max_iterations" and load_checkpoint(path_b).iteration == 17
    resumed = PSO(objective, problem, seed=12345, **options).run(load_checkpoint(path_b))  # seed ignored
    results_equal(full, resumed)

    # C: KeyboardInterrupt in the 24th objective call (call 0 is the initial swarm)
    calls = {"n": 0}

    def interrupting(X):
        if calls["n"] == 24:
            raise KeyboardInterrupt
        calls["n"] += 1
        return objective(X)

    path_c = tmp_path / "c.npz"
    seen = []

    def callback(info):
        seen.append(info.iteration)
        if info.iteration == 11:  # periodic checkpoints: every 5 iterations
            assert load_checkpoint(path_c).iteration == 10

    interrupted = PSO(interrupting, problem, seed=3, on_checkpoint=writer(path_c), checkpoint_every=5,
                      callback=callback, **options).run()
    assert interrupted.interrupted and interrupted.stop_reason == "interrupted"
    assert interrupted.iterations == 23 and seen == list(range(24))
    state = load_checkpoint(path_c)
    state_fields_equal(state, interrupted.state)
    resumed = PSO(objective, problem, **options).run(state)
    results_equal(full, resumed)


def load_checkpoint_after(objective, problem, options, iterations, tmp_path):
    """The archive size of the run stopped after `iterations` iterations, read back from its checkpoint."""
    path = tmp_path / "probe.npz"
    PSO(objective, problem, seed=3, **{**options, "max_iterations": iterations}, on_checkpoint=writer(path)).run()
    state = load_checkpoint(path)
    assert state.restarts and state.iteration == iterations
    return state.archive_costs.size


# ----------------------------------------------------------------------------------------------
# 7: checkpoint atomicity and the stopping rule
# ----------------------------------------------------------------------------------------------
def test_checkpoint_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "run.npz"
    state_a = PSO(mixed, MIXED, seed=1, max_iterations=4).run().state
    state_b = PSO(mixed, MIXED, seed=2, max_iterations=9).run().state

    replaced, synced = [], []
    real_replace, real_fsync = os.replace, os.fsync
    monkeypatch.setattr(os, "replace", lambda src, dst: (replaced.append((src, dst)), real_replace(src, dst)))
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    save_checkpoint(path, state_a)
    assert os.listdir(tmp_path) == ["run.npz"]  # no temporary file left
    (src, dst), = replaced
    assert os.path.dirname(src) == str(tmp_path) and dst == path  # temp file in the same folder
    assert synced
    state_fields_equal(load_checkpoint(path), state_a)
    assert load_checkpoint(path).rng_state == state_a.rng_state  # JSON round trip of the RNG state

    # a write that fails (or is interrupted) half-way leaves the old checkpoint and no temp file
    def failing_savez(handle, **arrays):
        handle.write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(pso.np, "savez", failing_savez)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(path, state_b)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["run.npz"]
    state_fields_equal(load_checkpoint(path), state_a)

    monkeypatch.setattr(os, "replace", lambda src, dst: (_ for _ in ()).throw(OSError("disk full")))
    with pytest.raises(OSError):
        save_checkpoint(path, state_b)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["run.npz"]
    state_fields_equal(load_checkpoint(path), state_a)

    save_checkpoint(path, state_b)
    state_fields_equal(load_checkpoint(path), state_b)
    assert os.listdir(tmp_path) == ["run.npz"]

    (tmp_path / "other.npz").write_bytes(b"")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="not a PSO checkpoint"):
        load_checkpoint(tmp_path / "other.npz")


def test_stopping_rule_by_tolerance():
    """A flat objective stops exactly when the window is first full; a plateau stops well before
    max_iterations; a never-feasible problem never stops by tolerance."""
    def flat(X):
        return np.ones(len(X)), np.zeros(len(X))

    box = Problem([-1.0, -1.0], [1.0, 1.0])
    result = optimise(flat, box, window=20, max_iterations=1000)
    assert (result.stop_reason, result.iterations) == ("tolerance", 20)

    result = optimise(plateau, Problem([-2.0] * 3, [2.0] * 3), tolerance=1e-4, window=50, max_iterations=1000)
    assert result.stop_reason == "tolerance" and 50 <= result.iterations < 1000
    assert result.best_cost == 0.09
    h, t, w = result.history_cost, result.iterations, 50
    assert t > w
    assert h[t - w] - h[t] <= 1e-4 * abs(h[t - w])  # the rule holds when it stopped ...
    assert not h[t - 1 - w] - h[t - 1] <= 1e-4 * abs(h[t - 1 - w])  # ... and not one iteration before

    def never_feasible(X):
        return np.ones(len(X)), np.ones(len(X))

    result = optimise(never_feasible, box, window=5, max_iterations=40)
    assert (result.stop_reason, result.iterations, result.feasible) == ("max_iterations", 40, False)

    result = optimise(flat, box, tolerance=None, max_iterations=40)
    assert (result.stop_reason, result.iterations) == ("max_iterations", 40)


# ----------------------------------------------------------------------------------------------
# 8: bounds, integer values, velocity clamp
# ----------------------------------------------------------------------------------------------
def test_bounds_and_integer_values_are_respected():
    """The optimum sits in a corner of the box (dims 0, 1 at the lower, 2, 3 at the upper bound), so
    the swarm keeps hitting the walls; every evaluated X must lie in the bounds, with the integer
    dimension in {1, 2, 4}; velocities stay within +-vmax, and the absorbing walls reach the
    corner exactly."""
    problem = Problem(lower=[-1.0, 0.0, -2.0, 10.0, 1.0], upper=[1.0, 0.5, 3.0, 20.0, 4.0], integers={4: (1, 2, 4)})
    calls = []

    def corner(X):
        assert X.shape == (50, 5)
        assert np.all(X >= problem.lower) and np.all(X <= problem.upper)
        assert set(np.unique(X[:, 4])) <= {1.0, 2.0, 4.0}
        calls.append(len(X))
        return X[:, 0] + X[:, 1] - X[:, 2] - 0.1 * X[:, 3] + (X[:, 4] - 3.2) ** 2, np.zeros(len(X))

    opt = PSO(corner, problem, max_iterations=150, tolerance=None, seed=5)
    state = opt.initialise()
    assert np.all(np.abs(state.velocities) <= problem.width / 2)
    while opt.stop_reason(state) is None:
        state = opt.step(state)
        assert np.all(np.abs(state.velocities) <= problem.width)
        assert np.all(state.positions >= problem.lower) and np.all(state.positions <= problem.upper)
    assert len(calls) == 151 and state.evaluations == 50 * 151
    np.testing.assert_array_equal(state.global_best_position, [-1.0, 0.0, 3.0, 20.0, 4.0])

    # nearest allowed value; half-way goes to the larger value
    np.testing.assert_array_equal(
        problem.to_allowed(np.array([[0, 0, 0, 10, x] for x in (1.0, 1.49, 1.5, 2.99, 3.0, 3.5, 4.0)]))[:, 4],
        [1, 1, 2, 2, 4, 4, 4])


# ----------------------------------------------------------------------------------------------
# Rules and contracts
# ----------------------------------------------------------------------------------------------
def test_deb_feasibility_rule():
    #             feasible beats infeasible | lower cost | lower violation | ties keep incumbent
    cost_a = np.array([9.0, 1.0, 5.0, 1.0, 0.0, 3.0])
    viol_a = np.array([0.0, 0.0, 0.1, 0.0, 0.2, 0.0])
    cost_b = np.array([0.0, 2.0, 0.0, 1.0, 0.0, 1.0])
    viol_b = np.array([1.0, 0.0, 0.3, 0.0, 0.2, 0.5])
    np.testing.assert_array_equal(better(cost_a, viol_a, cost_b, viol_b), [True, True, True, False, False, True])
    np.testing.assert_array_equal(better(cost_b, viol_b, cost_a, viol_a), [False, False, False, False, False, False])


def test_ring_neighbourhood_best():
    costs = np.array([5.0, 1.0, 7.0, 3.0, 0.0, 9.0])
    violations = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0])  # particle 4 is infeasible
    np.testing.assert_array_equal(pso._ring_bests(costs, violations), [1, 1, 1, 3, 3, 0])


def test_islands_are_disjoint_rings():
    """islands=k: k rings of consecutive particles (array_split sizes); no neighbourhood crosses two;
    islands=1 is the thesis's one ring."""
    costs = np.array([5.0, 1.0, 7.0, 3.0, 0.0, 9.0, 2.0])
    violations = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])  # particle 4 is infeasible
    np.testing.assert_array_equal(pso.island_of(7, 3), [0, 0, 0, 1, 1, 2, 2])
    np.testing.assert_array_equal(pso._ring_bests(costs, violations, 1), pso._ring_bests(costs, violations))
    # islands {0, 1, 2}, {3, 4}, {5, 6}: particle 0's ring neighbours are 2 and 1, particle 3's only 4
    np.testing.assert_array_equal(pso._ring_bests(costs, violations, 3), [1, 1, 1, 3, 3, 6, 6])
    np.testing.assert_array_equal(pso._ring_bests(costs, violations, 7), np.arange(7))


def test_islands_search_independently():
    """After a run every particle's neighbourhood best is a member of its own island (no island
    attracts another's particles), and the islands give another search than the one ring."""
    result = optimise(mixed, MIXED, seed=4, max_iterations=30, n_particles=12, islands=3)
    state = result.state
    island = pso.island_of(12, 3)
    assert np.all(island[state.neighbour_best] == island)
    single = optimise(mixed, MIXED, seed=4, max_iterations=30, n_particles=12)
    assert not np.array_equal(single.state.best_positions, state.best_positions)
    with pytest.raises(ValueError, match="islands"):
        PSO(mixed, MIXED, islands=0)


def test_callback_info_and_history():
    infos = []
    result = optimise(mixed, MIXED, seed=0, max_iterations=12, n_particles=8, callback=infos.append)
    assert [i.iteration for i in infos] == list(range(13))
    assert [i.evaluations for i in infos] == [8 * (k + 1) for k in range(13)]
    assert len(result.history_cost) == len(result.history_violation) == len(result.history_feasible_fraction) == 13
    last = infos[-1]
    assert last.best_cost == result.best_cost and np.array_equal(last.best_position, result.best_position)
    assert last.feasible == result.feasible and 0.0 <= last.feasible_fraction <= 1.0
    assert np.all(np.diff([i.wall_time for i in infos]) >= 0)  # accumulated over the iterations


def test_wall_time_counts_every_step_with_its_objective():
    """wall_time is the time of all steps so far, the objective's included: with an objective that
    sleeps 2 ms per call (time.sleep sleeps at least that long), iteration k reports at least
    (k + 1) x 2 ms; the result's wall_time is that of the last iteration."""
    pause_s = 0.002

    def slow_mixed(X):
        time.sleep(pause_s)
        return mixed(X)

    infos = []
    result = optimise(slow_mixed, MIXED, seed=0, max_iterations=5, n_particles=4, callback=infos.append)
    assert [i.iteration for i in infos] == list(range(6))
    for info in infos:
        assert info.wall_time >= (info.iteration + 1) * pause_s, (info.iteration, info.wall_time)
    assert result.wall_time == infos[-1].wall_time


def test_problem_and_objective_contracts():
    with pytest.raises(ValueError, match="lower == upper"):
        Problem([0.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="lower > upper"):
        Problem([2.0], [1.0])
    with pytest.raises(ValueError, match="not within its bounds"):
        Problem([1.0], [2.0], integers={0: (1, 3)})
    with pytest.raises(ValueError, match="at least two"):
        Problem([1.0, 0.0], [2.0, 1.0], integers={0: (1,)})
    box = Problem([0.0], [1.0])
    with pytest.raises(ValueError, match="negative violation"):
        optimise(lambda X: (X[:, 0], -np.ones(len(X))), box, max_iterations=1)
    with pytest.raises(ValueError, match="shape"):
        optimise(lambda X: (X[:, 0], np.zeros(len(X) + 1)), box, max_iterations=1)
    with pytest.raises(ValueError, match="particles"):
        PSO(shifted_sphere, Problem([-5.0] * 5, [5.0] * 5), n_particles=7).run(
            PSO(shifted_sphere, Problem([-5.0] * 5, [5.0] * 5), max_iterations=1).run().state)

    # NaN costs count as +inf, NaN violations as infinitely infeasible
    def sometimes_nan(X):
        cost = X[:, 0].copy()
        cost[X[:, 0] < 0.5] = np.nan
        return cost, np.where(X[:, 0] > 0.9, np.nan, 0.0)

    result = optimise(sometimes_nan, box, seed=0, max_iterations=100, n_particles=10)
    assert result.feasible and 0.5 <= result.best_position[0] <= 0.9
    np.testing.assert_allclose(result.best_cost, 0.5, atol=1e-4)  # approached from above only


def test_nan_violations_count_as_infinitely_infeasible():
    """A NaN violation (an evaluation the model cannot define) ranks below every finite one: a
    particle whose personal best is undefined takes the first defined point it reaches, even an
    infeasible one (the rule of PSO._evaluate, NaN -> inf; without it Deb's comparisons with NaN are
    all false and the undefined best would stay forever). Here nothing is feasible: the violation
    is 1 + x for x >= 0 and undefined for x < 0."""
    problem = Problem(lower=np.array([-1.0]), upper=np.array([1.0]))
    seen_defined = np.zeros(16, dtype=bool)

    def objective(X):
        x = X[:, 0]
        violation = np.where(x < 0.0, np.nan, 1.0 + x)
        seen_defined[:] |= np.isfinite(violation)  # row j is particle j
        return np.zeros(len(x)), violation

    state = PSO(objective, problem, n_particles=16, max_iterations=30, seed=1).run().state
    start = PSO(lambda X: (np.zeros(len(X)), np.ones(len(X))), problem, n_particles=16, seed=1).initialise()
    assert np.any(start.positions[:, 0] < 0.0)  # some particles start where the model is undefined ...
    # ... and every particle that reached a defined point holds a finite best
    assert np.all(np.isfinite(state.best_violations[seen_defined])), state.best_violations
    assert np.isfinite(state.global_best_violation) and state.global_best_position[0] >= 0.0


# ----------------------------------------------------------------------------------------------
# Island restarts
# ----------------------------------------------------------------------------------------------
WELL_CENTRES = np.random.default_rng(0).uniform(-4.0, 4.0, (12, 3))
WELL_DEPTHS = np.r_[0.0, np.linspace(0.3, 1.0, 11)]
WELL_WIDTHS = np.r_[0.4, np.full(11, 1.5)]


def wells(X):
    """12 quadratic wells in [-5, 5]^3: the global one (f = 0) is narrow (width 0.4), the 11 local
    ones (f = 0.3 ... 1.0) wide (1.5), so a converged island sits in a local well unless it sampled
    the narrow one."""
    d2 = np.sum((X[:, None, :] - WELL_CENTRES[None]) ** 2, axis=2)
    return np.min(WELL_DEPTHS + d2 / WELL_WIDTHS ** 2, axis=1), np.zeros(len(X))


def test_restarts_find_the_global_basin_from_more_seeds_at_equal_budget():
    """4 islands of 10, 300 iterations each way (12,040 evaluations, tolerance rule off): restarts
    after 30 stagnant iterations reach the narrow well from more seeds. Measured over seeds 1-20:
    4 without restarts, 10 with them (window 20: 10, 30: 12); over seeds 1-12: 3 against 7."""
    box = Problem([-5.0] * 3, [5.0] * 3)
    hits = {}
    for window in (None, 30):
        runs = [PSO(wells, box, n_particles=40, islands=4, max_iterations=300, tolerance=None, seed=seed,
                    restart_window=window).run() for seed in range(1, 13)]
        assert all(r.evaluations == 40 * 301 for r in runs)
        hits[window] = sum(r.best_cost < 0.2 for r in runs)
    assert hits[30] >= hits[None] + 3, hits


def test_a_stagnant_island_is_restarted_and_its_best_kept():
    """Step by step: an island the rule calls stagnant is re-initialised in the next iteration (its
    particles evaluated where they were drawn, inside the box, and those evaluations its personal
    bests), its old personal bests go to the archive with its island and attempt number, the other
    islands' particles move as usual, and the global best never gets worse."""
    box = Problem([-5.0] * 3, [5.0] * 3)
    opt = PSO(wells, box, n_particles=30, islands=3, seed=2, restart_window=10)
    island = pso.island_of(30, 3)
    state = opt.initialise()
    assert state.restarts and state.archive_costs.size == 0
    restarted = 0
    for _ in range(200):
        stagnant = opt.stagnant_islands(state)
        new = opt.step(state)
        fresh = np.isin(island, stagnant)
        assert np.array_equal(new.best_positions[fresh], box.to_allowed(new.positions[fresh]))
        cost, _ = wells(new.positions[fresh])
        assert np.array_equal(new.best_costs[fresh], cost)  # reset to the new positions, even if worse
        kept = state.archive_costs.size
        for k in stagnant:
            rows = slice(kept, kept + 10)
            assert np.array_equal(new.archive_positions[rows], state.best_positions[island == k])
            assert np.array_equal(new.archive_costs[rows], state.best_costs[island == k])
            assert np.all(new.archive_island[rows] == k)
            assert np.all(new.archive_attempt[rows] == state.island_restarts[k])
            assert new.island_restarts[k] == state.island_restarts[k] + 1
            assert new.island_attempt_start[k] == new.iteration
            kept += 10
        assert new.archive_costs.size == kept
        assert new.global_best_cost <= state.global_best_cost
        assert new.global_best_cost == min(np.min(new.best_costs), np.min(new.archive_costs, initial=np.inf))
        moving = ~fresh
        assert np.all(new.best_costs[moving] <= state.best_costs[moving])  # as without restarts
        restarted += len(stagnant)
        state = new
    assert restarted >= 6 and np.all(state.island_restarts >= 1)


def test_stopping_rule_with_restarts():
    """With restarts the run stops when every island has completed an attempt begun after the global
    best last improved: on a flat objective (which never improves), attempt 0 (begun at iteration 0,
    with the reference) stagnates at 10 and is restarted in iteration 11; attempt 1 stagnates at 21,
    is restarted in iteration 22, and the run stops there."""
    def flat(X):
        return np.ones(len(X)), np.zeros(len(X))

    box = Problem([-1.0, -1.0], [1.0, 1.0])
    result = optimise(flat, box, n_particles=12, islands=3, window=20, max_iterations=1000, restart_window=10)
    assert (result.stop_reason, result.iterations) == ("tolerance", 22)
    assert result.state.island_restarts.tolist() == [2, 2, 2]
    assert result.state.island_attempt_start.tolist() == [22, 22, 22]
    assert result.state.archive_costs.size == 24
    # the tolerance rule off: restarts go on to max_iterations
    result = optimise(flat, box, n_particles=12, islands=3, tolerance=None, max_iterations=60, restart_window=10)
    assert (result.stop_reason, result.iterations) == ("max_iterations", 60)
    assert result.state.island_restarts.tolist() == [5, 5, 5]


def test_stop_rule_global_best_with_restarts_is_the_thesis_rule():
    """stop_rule="global_best": with restarts the run stops as without them, when the global best
    improved by no more than `tolerance` over `window` iterations: on the flat objective above at
    iteration 20 (= window), where "every_island" (the default) waits until 22; the restarts go on
    meanwhile (each island restarted once at 11) and the state keeps its island bookkeeping."""
    def flat(X):
        return np.ones(len(X)), np.zeros(len(X))

    box = Problem([-1.0, -1.0], [1.0, 1.0])
    options = dict(n_particles=12, islands=3, window=20, max_iterations=1000, restart_window=10)
    result = optimise(flat, box, stop_rule="global_best", **options)
    assert (result.stop_reason, result.iterations) == ("tolerance", 20)
    assert result.state.island_restarts.tolist() == [1, 1, 1] and result.state.archive_costs.size == 12
    assert optimise(flat, box, **options).iterations == 22  # the default rule, every_island
    assert optimise(flat, box, stop_rule="every_island", **options).iterations == 22
    with pytest.raises(ValueError, match="stop_rule must be one of"):
        PSO(flat, box, stop_rule="never")


def test_restart_options_and_states_must_match():
    box = Problem([-1.0, -1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="restart_window"):
        PSO(plateau, box, restart_window=0)
    plain = optimise(plateau, box, max_iterations=5, n_particles=8, islands=2)
    assert not plain.state.restarts and plain.state.archive_costs is None
    with pytest.raises(ValueError, match="without island restarts"):
        PSO(plateau, box, n_particles=8, islands=2, restart_window=5).run(plain.state)
    restarted = optimise(plateau, box, max_iterations=5, n_particles=8, islands=2, restart_window=5)
    with pytest.raises(ValueError, match="with island restarts"):
        PSO(plateau, box, n_particles=8, islands=2).run(restarted.state)
    with pytest.raises(ValueError, match="islands"):
        PSO(plateau, box, n_particles=8, islands=4, restart_window=5).run(restarted.state)
