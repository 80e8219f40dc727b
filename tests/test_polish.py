"""The local polish (taichi_flap.optimise.polish) and its KKT certificate on analytic problems."""
import hashlib

import numpy as np
import pytest

pytest.importorskip("scipy")

from taichi_flap.optimise.certificate import KKT_TOLERANCE, kkt_certificate
from taichi_flap.optimise.polish import STEP_MAX, STEP_MIN, polish, step_for_noise


def analytic(X):
    """min (x0-2)^2 + (x1-1)^2 + (x2+1)^2 + (n-2.4)^2, c0 = 2 - x0 - x1 >= 0 (active),
    c1 = 10 - x0^2 - x1^2 >= 0 (inactive), x2 in [0, 5] (lower bound active), n in {1, 2, 3}."""
    x0, x1, x2, n = X.T
    f = (x0 - 2) ** 2 + (x1 - 1) ** 2 + (x2 + 1) ** 2 + (n - 2.4) ** 2
    c = np.stack([2 - x0 - x1, 10 - x0 ** 2 - x1 ** 2], axis=1)
    return f, c


LOWER, UPPER = np.array([-3.0, -3.0, 0.0, 1.0]), np.array([3.0, 3.0, 5.0, 3.0])


def test_polish_finds_the_known_optimum_with_its_multipliers():
    calls = []

    def fun(X):
        calls.append(X.shape[0])
        return analytic(X)

    r = polish(fun, [-2.0, 2.5, 3.0, 1.0], LOWER, UPPER, integers={3: (1, 2, 3)})
    assert r.integers == {3: 2} and r.x[3] == 2
    assert np.allclose(r.x[:3], [1.5, 0.5, 0.0], atol=1e-6)
    assert r.fun == pytest.approx(1.66, abs=1e-6)
    cert = r.certificate
    assert cert.certified and cert.reasons == []
    assert cert.stationarity < 1e-6 and cert.feasibility <= 1e-6
    assert cert.active_constraints == [0]  # c1 inactive
    assert cert.multipliers[0] == pytest.approx(1.0, abs=1e-6) and cert.multipliers[1] == 0.0
    assert cert.lower_bounds == [2] and cert.upper_bounds == []
    assert cert.bound_multipliers[2] == pytest.approx(2.0, abs=1e-6)  # d f / d x2 at the bound
    assert [t[0][3] for t in r.tried] == [1, 2, 3]  # every integer value polished
    # one call per gradient: every batch is 1 member (a line-search point), 2n + 1 (a gradient, or a
    # step probe) or the 2 x 9 of the noise probe
    assert set(calls) <= {1, 2 * 3 + 1, 18} and 2 * 3 + 1 in calls


def test_multiplier_is_the_cost_of_tightening_the_constraint():
    """lambda = d f* / d b: tighten c0 to 2 - b - x0 - x1 >= 0 and compare."""
    def shifted(b):
        def fun(X):
            f, c = analytic(X)
            c[:, 0] -= b
            return f, c
        return fun

    base = polish(shifted(0.0), [0.0, 0.0, 1.0, 2.0], LOWER, UPPER, integers={3: (1, 2, 3)})
    b = 1e-3
    tight = polish(shifted(b), [0.0, 0.0, 1.0, 2.0], LOWER, UPPER, integers={3: (1, 2, 3)})
    assert (tight.fun - base.fun) / b == pytest.approx(base.certificate.multipliers[0], rel=1e-3)


def test_an_unfinished_polish_is_not_certified_and_says_why():
    r = polish(analytic, [0.0, 0.0, 3.0, 2.0], LOWER, UPPER, integers={3: (2, 3)}, max_iterations=0)
    assert np.array_equal(r.x[:3], [0.0, 0.0, 3.0])  # no iteration: the (feasible) start
    assert not r.certificate.certified
    assert any("stationarity" in why for why in r.certificate.reasons)


def test_an_infeasible_end_is_restored_or_the_best_point_kept():
    """From an infeasible start with one SLSQP iteration per attempt the polish ends strictly
    feasible (restarts from the end, else its best evaluated point), never worse than a feasible start."""
    r = polish(analytic, [2.5, 2.5, 3.0, 2.0], LOWER, UPPER, integers={3: (2,)}, max_iterations=1)
    assert r.feasible and np.min(r.constraints) >= 0.0
    s = polish(analytic, [0.0, 0.0, 3.0, 2.0], LOWER, UPPER, integers={3: (2,)}, max_iterations=1)
    assert s.feasible and s.fun <= analytic(np.array([[0.0, 0.0, 3.0, 2.0]]))[0][0]


def test_certificate_of_an_infeasible_point_names_the_violation():
    cert = kkt_certificate(np.array([0.5]), np.array([0.0]), np.array([-0.1]), np.array([[1.0]]))
    assert not cert.certified and "violation" in cert.reasons[0]


def _hash_noise(X, eps):
    """Deterministic noise, uniform in [-eps, eps] (deviation eps / sqrt 3), a function of x."""
    out = np.empty(X.shape[0])
    for j, row in enumerate(X):
        h = int.from_bytes(hashlib.sha256(row.tobytes()).digest()[:8], "little")
        out[j] = eps * (2.0 * h / 2.0 ** 64 - 1.0)
    return out


@pytest.mark.parametrize("eps", [1e-12, 1e-9, 1e-7, 1e-6])
def test_step_rule_keeps_the_gradient_error_below_the_kkt_tolerance(eps):
    """Noise eps (as an induced-flow solve stopped at a tolerance leaves it) -> the measured noise
    is within a factor 3 of it, and the step (3 eps)^(1/3) gives a gradient error (relative, per
    box width) well below the KKT tolerance, smaller than a much smaller or a much larger step."""
    lower, upper = np.zeros(3), np.ones(3)

    def fun(X):  # a smooth objective of size ~1 with a third derivative ~1, plus noise
        f = 1.0 + np.sin(X[:, 0]) + 0.5 * X[:, 1] ** 3 + np.exp(X[:, 2]) / 3
        return f * (1.0 + _hash_noise(X, eps)), np.zeros((X.shape[0], 0))

    from taichi_flap.optimise.polish import _Counter, _Scaled

    x = np.array([0.4, 0.6, 0.5])
    exact = np.array([np.cos(0.4), 1.5 * 0.36, np.exp(0.5) / 3])
    s = _Scaled(_Counter(fun), lower, upper, np.arange(3), x.copy())
    f0 = s.values(x)[0]
    noise, _ = s.noise(x, f0)
    deviation = eps / np.sqrt(3)
    assert deviation / 3 <= noise <= 3 * deviation
    h = step_for_noise(noise)
    assert STEP_MIN <= h <= STEP_MAX

    def error(step):
        s.step, s.gradients = step, {}
        return np.max(np.abs(s.derivatives(x)[0] - exact)) / f0

    e = error(h)
    assert e < KKT_TOLERANCE / 10
    if h > STEP_MIN * 100:  # the rule's step beats steps 100x away (noise- or truncation-dominated)
        assert e <= error(h / 100) and e <= error(min(0.2, h * 100))


def test_the_evaluation_budget_stops_the_polish_at_its_best_point():
    r = polish(analytic, [0.0, 0.0, 3.0, 2.0], LOWER, UPPER, integers={3: (1, 2, 3)}, max_evaluations=60)
    # the start, its noise probe and step probes (1 + 18 + 2 x 7 = 33), then SLSQP within the budget; the
    # certificate's batch (7) and its check at twice the steps (7) beyond it
    assert r.evaluations <= 60 + 2 * (2 * 3 + 1)
    assert r.feasible and r.fun <= analytic(np.array([[0.0, 0.0, 3.0, 2.0]]))[0][0]
    assert len(r.tried) < 3  # no budget left for every integer value


def _rosenbrock(X):
    """1 + Rosenbrock in 5 dimensions (curved valley, ill-conditioned), an inactive ball constraint."""
    f = 1.0 + np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)
    return f, np.stack([10 - np.sum(X ** 2, axis=1)], axis=1)


def test_the_final_polish_converges_well_past_the_kkt_tolerance():
    """polish_phase's final polish (SLSQP ftol FINAL_FTOL = 1e-10) ends an order of magnitude below
    the documented 1e-3, where ftol 1e-6 (the search-grid polishes') stops within a factor 2 of it;
    never worse than its start."""
    from taichi_flap.optimise.polish import FINAL_FTOL, polish_phase

    assert KKT_TOLERANCE == 1e-3 and FINAL_FTOL == 1e-10
    lo, hi = -2 * np.ones(5), 2 * np.ones(5)
    x0 = np.array([-1.2, 1.0, -0.5, 0.3, 0.8])
    loose = polish(_rosenbrock, x0, lo, hi, ftol=1e-6)
    phase = polish_phase(_rosenbrock, [x0], lo, hi)
    final = phase.final.certificate
    assert loose.certificate.stationarity > 2e-4
    assert final.certified and final.stationarity <= 1e-4 < loose.certificate.stationarity
    assert phase.final.fun <= phase.starts[0].fun
    assert phase.evaluations == phase.starts[0].evaluations + phase.full_evaluations


def _rosenbrock_with_a_noisy_constraint(eps, scale=1.0):
    """_rosenbrock with its inactive constraint times ``scale`` carrying an absolute noise eps (as
    the induced-flow solve leaves one in L/W, T/W and P/W), the objective smooth."""
    def fun(X):
        f, c = _rosenbrock(X)
        return f, scale * c + _hash_noise(X, eps)[:, None]
    return fun


def test_a_constraint_in_large_units_sets_neither_the_step_nor_ftol(monkeypatch):
    """Each constraint's noise is measured relative to its scale (constraint_scales), as the
    objective's relative to |f|: P_max - P/W in W/kg (~40) carried 6e-8 W/kg of noise, 1e-9 of its
    size, and counted in absolute units it set the step and floored ftol at 10 x that (hawk moth,
    seed 3 of OPTIMISATION.md's fourth round: ftol 1.3e-6 in place of 1e-10, KKT 5.1e-3)."""
    import scipy.optimize

    from taichi_flap.optimise import polish as P

    lo, hi = -2 * np.ones(5), 2 * np.ones(5)
    x0 = np.array([-1.2, 1.0, -0.5, 0.3, 0.8])
    fun = _rosenbrock_with_a_noisy_constraint(1e-6, scale=1000.0)  # 1e-9 of its size
    seen, minimize = [], scipy.optimize.minimize

    def spy(*args, **kwargs):
        seen.append(kwargs["options"]["ftol"])
        return minimize(*args, **kwargs)
    monkeypatch.setattr(scipy.optimize, "minimize", spy)
    phase = P.polish_phase(fun, [x0], lo, hi, constraint_scales=[1000.0])
    final = phase.final
    assert final.objective_noise < 1e-12  # the smooth objective's own noise
    assert 1e-10 < final.noise < 1e-8  # the constraint's, relative to its 1000
    assert 3e-4 < final.step < 3e-3  # (3 noise)^(1/3), not the 1e-2 cap of 6e-7 absolute
    assert seen[-1] == P.FINAL_FTOL  # the final polish's ftol, not floored by the constraint's noise
    assert final.certificate.certified and final.certificate.stationarity <= 1e-4


def test_the_steps_follow_each_dimensions_third_derivative():
    """The step rule (3 eps)^(1/3) assumes a third derivative ~1 per box width; Rosenbrock's (box
    width 4) is ~1e5, the hawk moth's pitching phase (box width 360 deg) ~1e4. A noise of 1e-9 in a
    constraint of order 1 alone sets the step to 1e-3, where the truncation error h^2 f'''/6 of
    Rosenbrock's gradient is ~1e-2: the final polish stopped uncertified at 9.8e-3. With the third
    derivative T_i measured (_Scaled.steps_for), the steps are (3 eps / T_i)^(1/3): certified."""
    from taichi_flap.optimise.polish import _Counter, _Scaled, polish_phase

    lo, hi = -2 * np.ones(5), 2 * np.ones(5)
    x0 = np.array([-1.2, 1.0, -0.5, 0.3, 0.8])
    phase = polish_phase(_rosenbrock_with_a_noisy_constraint(1e-9), [x0], lo, hi)
    final = phase.final
    assert final.certificate.certified and final.certificate.stationarity <= 1e-4
    assert 5e-4 < final.step < 2e-3  # the noise rule's h0
    assert np.all(final.steps[:4] < final.step / 10)  # the curved valley's dimensions
    # where the third derivative is known: f = 10 + sum k_i u_i^3 / 6 on [0, 1]^3 (f''' = k_i)
    k = np.array([1e-3, 1e2, 1e5])
    s = _Scaled(_Counter(lambda X: (10.0 + X ** 3 @ k / 6, np.zeros((X.shape[0], 0)))),
                np.zeros(3), np.ones(3), np.arange(3), np.full(3, 0.5))
    steps, T = s.steps_for(np.full(3, 0.5), 1e-9, 10.0)
    assert T[0] == 1.0 and T[1:] == pytest.approx(k[1:] / 10.0, rel=1e-3)
    assert steps == pytest.approx((3e-9 / np.maximum(1.0, k / 10.0)) ** (1 / 3), rel=1e-3)


def test_forward_differences_are_first_order_with_n_plus_one_members():
    """differences="forward": one batch of n + 1 members (u and u + h e_i; u - h e_i where u_i + h
    would leave the box), every member inside the box, and an error h f''/2 per dimension: halving
    the step halves it (first order), where the central rule's error is second order."""
    from taichi_flap.optimise.polish import _Counter, _Scaled

    k = np.array([2.0, 6.0, 0.5])  # f = 1 + sum k_i u_i^2 / 2: f'' = k_i, f''' = 0
    batches = []

    def fun(X):
        batches.append(X.copy())
        return 1.0 + X ** 2 @ k / 2, (1.0 - X[:, :1]) ** 2

    s = _Scaled(_Counter(fun), np.zeros(3), np.ones(3), np.arange(3), np.zeros(3), differences="forward")
    u = np.array([0.3, 0.6, 1.0])  # the last at its upper bound: a backward member
    h = 1e-3
    grad, jac = s.forward_differences(u, h)
    assert batches[-1].shape == (4, 3) and np.all((batches[-1] >= 0) & (batches[-1] <= 1))
    assert batches[-1][3, 2] == pytest.approx(1.0 - h)
    exact = k * u
    signs = np.array([1.0, 1.0, -1.0])
    assert grad == pytest.approx(exact + signs * h * k / 2, rel=1e-9)  # the truncation error h f''/2
    assert jac[0] == pytest.approx([-2 * (1 - 0.3) + h, 0.0, 0.0], abs=1e-12)
    half, _ = s.forward_differences(u, h / 2)
    assert np.abs(half - exact) == pytest.approx(np.abs(grad - exact) / 2, rel=1e-6)
    s.step = h
    assert s.derivatives(u)[0] == pytest.approx(grad, rel=1e-12)  # SLSQP's gradients: the forward ones
    with pytest.raises(ValueError, match="differences must be one of"):
        polish(analytic, [0.0, 0.0, 3.0, 2.0], LOWER, UPPER, differences="backward")


def test_forward_starts_then_a_central_final_polish_certify_the_known_optimum():
    """polish_phase's default: the starts polished with forward differences (n + 1 = 4 members per
    gradient), the final polish central (2n + 1 = 7), whose certificate is the one reported: the
    analytic optimum to 1e-6 with its multipliers, as with central differences throughout."""
    from taichi_flap.optimise.polish import SEARCH_DIFFERENCES, forward_step_for_noise, polish_phase

    assert SEARCH_DIFFERENCES == "forward"
    sizes = []

    def fun(X):
        sizes.append(X.shape[0])
        return analytic(X)

    starts = [[-2.0, 2.5, 3.0, 1.0], [2.5, -2.5, 4.0, 3.0]]
    phase = polish_phase(fun, starts, LOWER, UPPER, integers={3: (1, 2, 3)})
    first_final = sum(r.evaluations for r in phase.starts)  # the starts' members come first
    n_start_members = 0
    for size in sizes:
        if n_start_members >= first_final:
            break
        n_start_members += size
        assert size in (1, 4, 18)  # line-search points, forward gradients, the noise probe
    assert 7 in sizes[len(sizes) // 2:]  # the final polish's central gradients
    final = phase.final
    assert np.allclose(final.x[:3], [1.5, 0.5, 0.0], atol=1e-6) and final.x[3] == 2
    # the final polish starts where a forward one ended (1.8e-6 here) and stops on SLSQP's ftol
    # 1e-10 of the objective's change: well below the 1e-3 tolerance, as with central starts
    assert final.certificate.certified and final.certificate.stationarity < 1e-5
    assert final.certificate.multipliers[0] == pytest.approx(1.0, abs=1e-6)
    assert final.certificate.bound_multipliers[2] == pytest.approx(2.0, abs=1e-6)
    # the forward starts end near the optimum too: first-order gradients at the step 2 eps^(1/2)
    assert all(abs(r.fun - 1.66) < 1e-5 for r in phase.starts)
    assert phase.starts[0].step == forward_step_for_noise(phase.starts[0].noise)
    central = polish_phase(analytic, starts, LOWER, UPPER, integers={3: (1, 2, 3)}, search_differences="central")
    assert central.final.fun == pytest.approx(final.fun, abs=1e-9)
