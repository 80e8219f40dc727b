"""Local constrained polish of an optimum: SLSQP on the free continuous parameters, batched
finite differences, integer parameters enumerated, and the KKT certificate of what it found.

This module knows nothing of aerodynamics and writes no files (NumPy and SciPy). It takes a *batch*
function ``fun(X) -> (f, c)``: ``X`` of shape ``(n, d)`` in the problem's units, the objective ``f``
of shape ``(n,)`` and the constraint values ``c`` of shape ``(n, m)``, ``c >= 0`` feasible (smooth
values, not violations: ``c = L/W - L_min``, not ``max(0, L_min - L/W)``).

Scaled coordinates: each continuous dimension is mapped to ``u = (x - lower) / (upper - lower)`` in
[0, 1]; SLSQP works on u with the box as its bounds, on the objective divided by ``f_scale`` =
|f(x0)| (so that its tolerances are relative). The integer dimensions (``integers = {dim: allowed
values}``) are held at each combination of allowed values in turn (for N in {1, 2}: two polishes)
and the best result by Deb's rule (feasible first, then the lower objective) is kept.

Gradients: ONE call of ``fun`` per gradient. At u the batch holds u itself and, for each continuous
dimension i, two members: ``u +- h e_i`` (central difference) or, where ``u_i +- h`` would leave the
box, ``u - h e_i, u - 2h e_i`` (or ``+h, +2h``) with the one-sided second-order formula
``(3 f0 - 4 f(-h) + f(-2h)) / 2h``. That is 2n + 1 members, objective and every constraint together
(the Jacobian of c comes from the same members).

Step size (the rule, tested in tests/test_polish.py): the objective carries the noise eps (relative
to f_scale) of the induced-flow solve, which stops at a tolerance, so the difference quotient has an
error ~ eps / h from the noise and ~ h^2 |f'''| / 6 from truncation. The sum is smallest at

    h_i = (3 eps / T_i)^(1/3), clipped to [STEP_MIN, STEP_MAX] = [1e-6, 1e-2],

per dimension i, T_i = max(1, |f'''| along i in scaled, relative units), which leaves a gradient
error of about eps^(2/3) T_i^(1/3) (1e-5 for eps = 1e-7.5 and T = 1). h0 = (3 eps)^(1/3) is the step
for T = 1 (``step_for_noise``); T_i is measured from the differences at h0 and 2 h0
(``_Scaled.steps_for``, two batches): a phase's box width (360 deg) holds whole harmonics of the
cycle, so its third derivative is ~1e4 (the hawk moth's pitching phase), and h0 there left a
truncation error of 8 % of that gradient (3.24 against 3.01). eps is measured by ``_Scaled.noise``
(9 members along a fixed direction at each of the spacings 1e-6 and 1e-5, one batch, the larger
estimate; the 4th differences of f and of each c: for independent noise of deviation s their mean
square is 70 s^2; Hamming's and More & Wild's estimator, simplified), the objective's relative to
f_scale and each constraint's relative to its scale (``constraint_scales``: a constraint in W/kg of
size 40 is not 40 times noisier than one in L/W); eps is the largest of them, and SLSQP's ftol is
floored by the objective's own part only. The rule is applied at each polish's start; SLSQP and the
certificate use the same steps (the certificate is of the gradient SLSQP converged on). ``step=``
overrides the rule (one step for every dimension).

Forward differences (``differences="forward"``, the search-grid starts of ``polish_phase`` by default):
u itself and u + h e_i (u - h e_i at the upper bound), n + 1 members per gradient, with the error
~ 2 eps / h from the noise and ~ h |f''| / 2 from truncation, smallest at h = 2 (eps / |f''|)^(1/2);
the step is h = 2 eps^(1/2) (|f''| = 1 in scaled, relative units), clipped as above
(``forward_step_for_noise``). Its gradient is first-order, good to about eps^(1/2) |f''| (for the hawk
moth's noise of 5e-11 on 40 x 400, 1.4e-5 times the curvature): enough to bring a start to its local
optimum and rank the starts, not to certify one. The final polish of ``polish_phase`` is always central
(its certificate is the one reported).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import itertools
import math
from typing import Callable, Mapping, Optional

import numpy as np

from .certificate import FEASIBILITY_TOLERANCE, KKT_TOLERANCE, Certificate, kkt_certificate

STEP_MIN = 1e-6
STEP_MAX = 1e-2
NOISE_SPACINGS = (1e-6, 1e-5)  # spacings (scaled coordinate) of the noise probe: the larger estimate counts.
# Independent noise gives the same at both; a function made of many small kinks (the robofly
# coefficients' |sin a|^1/2 at every grid node) shows them as noise ~ proportional to the spacing, and
# a probe 8e-6 long often misses them (hawk moth: 4e-10 or 1e-14 at 1e-6 by the point, 1e-9..1e-8 at 1e-5)
NOISE_POINTS = 9  # 4th differences of 9 points: 5 of them
DEFAULT_MAX_ITERATIONS = 100
FULL_GRID_MARGIN = 10.0  # the last polish aims 10 x the feasibility tolerance inside: strictly feasible
# there for Deb's rule (a cost of lambda x 1e-5: 4e-4 W/kg for the hawk moth's lift)
RESTARTS = 2  # SLSQP restarted from its end where that is infeasible, at most this often
FINAL_FTOL = 1e-10  # SLSQP's ftol on the final (full-grid) polish: with the default 1e-6 (tolerance**2) SLSQP
# stopped the hawk-moth polishes at KKT residuals of 1.01-1.04e-3, just above the 1e-3 tolerance
NOISE_FTOL_FACTOR = 10.0  # ftol is never set below this times the measured relative noise
MIN_GRADIENTS_PER_START = 10  # polish_phase polishes no more starts than the budget affords this many
# gradients each (one more share for the full grid): on tiny test swarms, one start
REFINE = 2  # SLSQP restarted from its (feasible) end while the certificate fails, at most this often
TARGET_MARGIN = 0.1  # SLSQP aims at c >= 0.1 x feasibility_tolerance: c >= 0 exactly at its end (Deb's rule
# elsewhere counts any c < 0 as infeasible), a shift of the optimum far below the tolerances

BatchFunction = Callable[[np.ndarray], "tuple[np.ndarray, np.ndarray]"]


DIFFERENCES = ("central", "forward")  # finite differences of a polish (module docstring)
SEARCH_DIFFERENCES = "forward"  # polish_phase's search-grid starts (and the best one's continuation); the
# final polish is central (docs/OPTIMISATION.md, tenth round)


def forward_step_for_noise(eps: float) -> float:
    """The forward-difference step (scaled coordinates) for a relative noise eps: 2 eps^(1/2),
    clipped to [STEP_MIN, STEP_MAX] (module docstring)."""
    if not math.isfinite(eps) or eps <= 0:
        return STEP_MIN
    return float(min(STEP_MAX, max(STEP_MIN, 2.0 * math.sqrt(eps))))


def step_for_noise(eps: float) -> float:
    """The central-difference step (scaled coordinates) for a relative noise eps: (3 eps)^(1/3),
    clipped to [STEP_MIN, STEP_MAX] (module docstring)."""
    if not math.isfinite(eps) or eps <= 0:
        return STEP_MIN
    return float(min(STEP_MAX, max(STEP_MIN, (3.0 * eps) ** (1.0 / 3.0))))


def _fourth_difference_noise(values: np.ndarray) -> float:
    """Noise deviation of a sequence of equally spaced values from its 4th differences."""
    d4 = np.diff(values, n=4)
    return float(math.sqrt(np.mean(d4 ** 2) / 70.0))


@dataclass
class PolishResult:
    x: np.ndarray  # problem units (all dimensions, integers at their polished values)
    fun: float
    constraints: np.ndarray  # (m,)
    feasible: bool  # min c >= -feasibility_tolerance
    certificate: Certificate
    iterations: int  # SLSQP iterations, all integer combinations together
    evaluations: int  # members evaluated (rows of X), all together
    batches: int  # calls of fun
    step: float  # the noise rule's step (3 noise)^(1/3) of the kept polish (scaled coordinates): the largest
    noise: float  # relative noise (objective's and constraints', the largest) measured at its start
    message: str  # SLSQP's message of the kept polish
    integers: dict  # dimension -> value of the kept polish
    gradient: np.ndarray  # d f / d x at x (problem units), continuous dimensions (NaN for integers)
    tried: list = field(default_factory=list)  # [(integers, fun, feasible, certified)] of each combination
    objective_noise: float = float("nan")  # the objective's own relative noise at the start (floors ftol)
    steps: Optional[np.ndarray] = None  # the step of each dimension (scaled coordinates; NaN for integers):
    # the noise rule's, smaller along a dimension of large third derivative (_Scaled.steps_for)


class BudgetExhausted(Exception):
    """The polish's evaluation budget is spent (caught inside polish: the best point so far is kept)."""


class _Counter:
    def __init__(self, fun, max_evaluations=None):
        self.fun, self.evaluations, self.batches = fun, 0, 0
        self.max_evaluations = max_evaluations
        self.enforce = True

    def __call__(self, X):
        X = np.atleast_2d(np.asarray(X, float))
        if self.enforce and self.max_evaluations is not None and self.evaluations + X.shape[0] > self.max_evaluations:
            raise BudgetExhausted
        f, c = self.fun(X.copy())
        f = np.asarray(f, float).reshape(X.shape[0])
        c = np.asarray(c, float).reshape(X.shape[0], -1)
        self.evaluations += X.shape[0]
        self.batches += 1
        return np.where(np.isfinite(f), f, np.inf), np.where(np.isfinite(c), c, -np.inf)


class _Scaled:
    """fun in scaled coordinates of the continuous dimensions, integers held; caches by u."""

    def __init__(self, counter, lower, upper, cont, template, differences="central"):
        self.counter, self.lower, self.upper, self.cont, self.template = counter, lower, upper, cont, template
        self.scheme = differences  # the gradients SLSQP gets (derivatives): central or forward
        self.width = upper[cont] - lower[cont]
        self.points = {}  # u bytes -> (f, c)
        self.where = {}  # u bytes -> u
        self.gradients = {}  # u bytes -> (grad f (n,), jac c (m, n)) in u
        self.step = STEP_MIN

    def to_x(self, U):
        U = np.atleast_2d(U)
        X = np.repeat(self.template[None, :], U.shape[0], axis=0)
        X[:, self.cont] = self.lower[self.cont] + np.clip(U, 0.0, 1.0) * self.width
        return X

    def values(self, u):
        key = np.asarray(u, float).tobytes()
        if key not in self.points:
            f, c = self.counter(self.to_x(u))
            self.points[key] = (float(f[0]), c[0])
            self.where[key] = np.array(u, float)
        return self.points[key]

    def incumbent(self, feasibility_tolerance=0.0):
        """The best point evaluated so far (line-search points and gradient centres) by Deb's rule,
        strictly feasible (c >= 0) first: (u, f, c)."""
        def rank(key):
            f, c = self.points[key]
            violation = float(max(0.0, -np.min(c, initial=0.0)))
            return _rank(violation <= feasibility_tolerance and np.isfinite(f), f, violation)
        key = min(self.points, key=rank)
        return self.where[key], self.points[key][0], self.points[key][1]

    def derivatives(self, u):
        u = np.asarray(u, float)
        key = u.tobytes()
        if key in self.gradients:
            return self.gradients[key]
        grad, jac = self.scheme_differences(u, self.step)
        self.gradients[key] = (grad, jac)
        return grad, jac

    def scheme_differences(self, u, step):
        """(grad f, jac c) at u with the step(s) ``step`` in this polish's own differences (``scheme``:
        central or forward), not cached."""
        return self.differences(u, step) if self.scheme == "central" else self.forward_differences(u, step)

    def differences(self, u, step):
        """(grad f (n,), jac c (m, n)) at u by differences with the step(s) ``step`` (a number or one
        per dimension): one batch of 2n + 1 members, not cached."""
        u = np.asarray(u, float)
        n = u.size
        steps = np.broadcast_to(np.asarray(step, float), (n,))
        members = [u]
        kinds = []
        for i in range(n):
            h = steps[i]
            e = np.zeros(n)
            e[i] = h
            if u[i] - h >= 0.0 and u[i] + h <= 1.0:
                members += [u + e, u - e]
                kinds.append("central")
            elif u[i] + h > 1.0:
                members += [u - e, u - 2 * e]
                kinds.append("backward")
            else:
                members += [u + e, u + 2 * e]
                kinds.append("forward")
        f, c = self.counter(self.to_x(np.array(members)))
        key = u.tobytes()
        if key not in self.points:
            self.points[key], self.where[key] = (float(f[0]), c[0]), u.copy()
        f0, c0 = f[0], c[0]
        grad = np.empty(n)
        jac = np.empty((c.shape[1], n))
        for i, kind in enumerate(kinds):
            a, b, h = 1 + 2 * i, 2 + 2 * i, steps[i]
            if kind == "central":
                grad[i] = (f[a] - f[b]) / (2 * h)
                jac[:, i] = (c[a] - c[b]) / (2 * h)
            elif kind == "backward":
                grad[i] = (3 * f0 - 4 * f[a] + f[b]) / (2 * h)
                jac[:, i] = (3 * c0 - 4 * c[a] + c[b]) / (2 * h)
            else:
                grad[i] = (-3 * f0 + 4 * f[a] - f[b]) / (2 * h)
                jac[:, i] = (-3 * c0 + 4 * c[a] - c[b]) / (2 * h)
        return grad, jac

    def forward_differences(self, u, step):
        """(grad f (n,), jac c (m, n)) at u by forward differences with the step(s) ``step``: u and
        u + h e_i (u - h e_i where u_i + h would leave the box), one batch of n + 1 members, not cached."""
        u = np.asarray(u, float)
        n = u.size
        steps = np.broadcast_to(np.asarray(step, float), (n,))
        signs = np.where(u + steps <= 1.0, 1.0, -1.0)
        members = np.vstack([u[None, :], u[None, :] + np.diag(signs * steps)])
        f, c = self.counter(self.to_x(members))
        key = u.tobytes()
        if key not in self.points:
            self.points[key], self.where[key] = (float(f[0]), c[0]), u.copy()
        h = signs * steps
        grad = (f[1:] - f[0]) / h
        jac = ((c[1:] - c[0][None, :]) / h[:, None]).T
        return grad, jac

    def steps_for(self, u, eps, f_scale, constraint_scales=None):
        """The step of each dimension at u for the relative noise eps: (3 eps / T_i)^(1/3) with T_i
        = max(1, the largest third derivative along dimension i of f / f_scale and of each c / its
        scale), clipped to [STEP_MIN, STEP_MAX]. T_i is measured from the differences at 2 h0 and h0
        (h0 = step_for_noise(eps)): D(h) = f' + h^2 f'''/6 + ..., so f''' ~ 2 (D(2 h0) - D(h0)) / h0^2.
        Two batches of 2n + 1 members. Where the third derivative is of order 1 or less (or drowned
        in the noise, which alone gives T ~ 1 at these steps) the step is h0, the rule for T = 1."""
        u = np.asarray(u, float)
        h0 = step_for_noise(eps)
        if not math.isfinite(eps) or eps <= 0:
            return np.full(u.size, h0), np.ones(u.size)
        g1, j1 = self.differences(u, h0)
        g2, j2 = self.differences(u, 2 * h0)
        scales = np.ones(j1.shape[0]) if constraint_scales is None else np.asarray(constraint_scales, float)
        rows = np.vstack([(g2 - g1)[None, :] / f_scale, (j2 - j1) / scales[:, None]])
        third = 2.0 * np.abs(rows) / h0 ** 2
        third = np.where(np.isfinite(third), third, np.inf)
        T = np.maximum(1.0, np.max(third, axis=0, initial=0.0))
        steps = np.clip((3.0 * eps / T) ** (1.0 / 3.0), STEP_MIN, STEP_MAX)
        return steps, T

    def noise(self, u, f_scale, constraint_scales=None):
        """Relative noise at u: (the objective's, / f_scale; each constraint's, / its scale), the
        larger of the estimates at the spacings NOISE_SPACINGS (one batch of 9 points each)."""
        n = u.size
        direction = np.where(np.arange(n) % 2 == 0, 1.0, -1.0) / math.sqrt(n)  # fixed: deterministic
        reach = NOISE_POINTS * max(NOISE_SPACINGS)
        direction = np.where(u + reach > 1.0, -np.abs(direction), direction)
        direction = np.where(u - reach < 0.0, np.abs(direction), direction)
        U = np.vstack([u[None, :] + spacing * np.arange(NOISE_POINTS)[:, None] * direction[None, :]
                       for spacing in NOISE_SPACINGS])
        f, c = self.counter(self.to_x(U))
        scales = np.ones(c.shape[1]) if constraint_scales is None else np.asarray(constraint_scales, float)
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(c))):
            return float("inf"), np.full(c.shape[1], np.inf)
        parts = [slice(k * NOISE_POINTS, (k + 1) * NOISE_POINTS) for k in range(len(NOISE_SPACINGS))]
        return (max(_fourth_difference_noise(f[p] / f_scale) for p in parts),
                np.array([max(_fourth_difference_noise(c[p, k] / scales[k]) for p in parts)
                          for k in range(c.shape[1])]))


def _rank(feasible, fun, violation):
    return (0, fun) if feasible else (1, violation)


def _not_worse_than_start(scaled, u, f, c, u_start, feasibility_tolerance):
    """(u, f, c), or the start where that ranks better by Deb's rule (a polish never ends worse)."""
    f0, c0 = scaled.values(u_start)

    def rank(f_, c_):
        violation = float(max(0.0, -np.min(c_, initial=0.0)))
        return _rank(violation <= feasibility_tolerance and np.isfinite(f_), f_, violation)
    if rank(f0, c0) < rank(f, c):
        return np.asarray(u_start, float), f0, c0
    return u, f, c


def polish(fun: BatchFunction, x0, lower, upper, *, integers: Optional[Mapping[int, tuple]] = None,
           step: Optional[float] = None, max_iterations: int = DEFAULT_MAX_ITERATIONS,
           tolerance: float = KKT_TOLERANCE, feasibility_tolerance: float = FEASIBILITY_TOLERANCE,
           ftol: Optional[float] = None, margin: Optional[float] = None,
           max_evaluations: Optional[int] = None, refine: int = 0,
           constraint_scales=None, differences: str = "central") -> PolishResult:
    """Polish x0 (problem units) on ``fun`` within [lower, upper]: SLSQP for each combination of the
    integer dimensions' allowed values, the best kept by Deb's rule, with its KKT certificate
    (taichi_flap.optimise.certificate; ``tolerance`` is the certificate's). ``step``: the
    finite-difference step in scaled coordinates (None: the noise rule of the module docstring).
    ``ftol``: SLSQP's objective tolerance (relative; default tolerance**2), floored at 1e-12 and at
    NOISE_FTOL_FACTOR x the objective's relative noise measured at the start.
    ``refine``: while the certificate fails at SLSQP's (feasible) end, SLSQP is restarted from there
    (a fresh quasi-Newton matrix) at most this often, within the budget.
    ``margin``: SLSQP aims at c >= margin (default TARGET_MARGIN x feasibility_tolerance).
    ``constraint_scales`` (m,): each constraint's noise is measured relative to its scale (the
    objective's relative to |f(x0)|); default 1 each (constraints of order 1).
    ``differences``: "central" (2n + 1 members per gradient, the step rule of the module docstring) or
    "forward" (n + 1 members, the step 2 eps^(1/2); first-order: a start's polish, not a certificate).
    ``max_evaluations``: budget of members over all integer values; when spent, SLSQP stops and the
    best point evaluated so far is kept (the certificate's own batch is allowed beyond it)."""
    from scipy.optimize import minimize

    if differences not in DIFFERENCES:
        raise ValueError(f"differences must be one of {DIFFERENCES}, not {differences!r}")
    lower = np.asarray(lower, float).reshape(-1)
    upper = np.asarray(upper, float).reshape(-1)
    x0 = np.clip(np.asarray(x0, float).reshape(-1), lower, upper)
    integers = {int(k): tuple(v) for k, v in (integers or {}).items()}
    cont = np.array([j for j in range(x0.size) if j not in integers], dtype=int)
    counter = _Counter(fun, max_evaluations)
    ftol_asked = tolerance ** 2 if ftol is None else float(ftol)
    margin = TARGET_MARGIN * feasibility_tolerance if margin is None else float(margin)
    kept, tried, total_iterations = None, [], 0
    combinations = list(itertools.product(*[integers[k] for k in sorted(integers)])) or [()]
    for combo in combinations:
        template = x0.copy()
        for k, value in zip(sorted(integers), combo):
            template[k] = value
        scaled = _Scaled(counter, lower, upper, cont, template, differences)
        u0 = (x0[cont] - lower[cont]) / scaled.width
        if kept is not None and counter.max_evaluations is not None and \
                counter.evaluations + 2 * cont.size + 10 > counter.max_evaluations:
            continue  # no budget left for another integer value
        counter.enforce = False  # the start and its noise probe are always evaluated
        f0, _ = scaled.values(u0)
        f_scale = abs(f0) if np.isfinite(f0) and f0 != 0 else 1.0
        objective_noise, constraint_noise = scaled.noise(u0, f_scale, constraint_scales)
        noise = float(max(objective_noise, np.max(constraint_noise, initial=0.0)))  # sets the step
        if step is not None:
            scaled.step = float(step)
        elif differences == "forward":  # 2 eps^(1/2), one step for every dimension
            scaled.step = forward_step_for_noise(noise)
        else:  # (3 noise / T_i)^(1/3) per dimension, T_i its measured third derivative (at least 1)
            scaled.step, _ = scaled.steps_for(u0, noise, f_scale, constraint_scales)
        counter.enforce = True
        # ftol is SLSQP's test on the objective's change: only the objective's own noise floors it
        ftol = max(1e-12, ftol_asked, NOISE_FTOL_FACTOR * objective_noise if math.isfinite(objective_noise) else 0.0)

        def objective(u):
            return scaled.values(u)[0] / f_scale

        def gradient(u):
            return scaled.derivatives(u)[0] / f_scale

        def cons(u):  # aimed a tenth of the feasibility tolerance inside, so that the end is strictly feasible
            return scaled.values(u)[1] - margin

        def cons_jac(u):
            return scaled.derivatives(u)[1]

        start, message = u0, "budget of evaluations spent"
        for attempt in range(1 + RESTARTS):  # a restart from an infeasible end (iteration limit) restores it
            try:
                res = minimize(objective, start, jac=gradient, method="SLSQP", bounds=[(0.0, 1.0)] * cont.size,
                               constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                               options={"maxiter": int(max_iterations), "ftol": ftol})
            except BudgetExhausted:
                u, f, c = scaled.incumbent(feasibility_tolerance)
                break
            message = str(res.message)
            total_iterations += int(res.nit)
            u = np.clip(np.asarray(res.x, float), 0.0, 1.0)
            f, c = scaled.values(u)
            if (np.min(c, initial=0.0) >= -feasibility_tolerance and np.isfinite(f)) or int(res.nit) == 0:
                break
            start = u
        counter.enforce = False  # the certificate's batch is allowed beyond the budget
        if np.min(c, initial=0.0) < 0.0 or not np.isfinite(f):
            # SLSQP ended (slightly) infeasible, e.g. at its iteration limit: the best point it has
            # evaluated by Deb's rule, strictly feasible first (the start among them), is kept (a run's
            # optimum is feasible only at c >= 0: within the tolerance is not enough for Deb's rule)
            u, f, c = scaled.incumbent(0.0)
        else:
            u, f, c = _not_worse_than_start(scaled, u, f, c, u0, feasibility_tolerance)
        grad, jac = scaled.derivatives(u)
        cert = kkt_certificate(u, grad, c, jac, f_scale=f_scale, tolerance=tolerance,
                               feasibility_tolerance=feasibility_tolerance)
        for _ in range(int(refine)):  # restart SLSQP from its end while the certificate fails
            if cert.certified or (counter.max_evaluations is not None and
                                  counter.evaluations + 2 * (2 * cont.size + 1) > counter.max_evaluations):
                break
            counter.enforce = True
            try:
                res = minimize(objective, u, jac=gradient, method="SLSQP", bounds=[(0.0, 1.0)] * cont.size,
                               constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                               options={"maxiter": int(max_iterations), "ftol": ftol})
                total_iterations += int(res.nit)
                message = str(res.message) + " (refined)"
                u_new = np.clip(np.asarray(res.x, float), 0.0, 1.0)
            except BudgetExhausted:
                u_new = scaled.incumbent(feasibility_tolerance)[0]
            counter.enforce = False
            f_new, c_new = scaled.values(u_new)
            if not (np.min(c_new, initial=0.0) >= 0.0 and np.isfinite(f_new)):
                u_new, f_new, c_new = scaled.incumbent(0.0)
            u_new, f_new, c_new = _not_worse_than_start(scaled, u_new, f_new, c_new, u, feasibility_tolerance)
            if np.array_equal(u_new, u):
                break
            u, f, c = u_new, f_new, c_new
            grad, jac = scaled.derivatives(u)
            cert = kkt_certificate(u, grad, c, jac, f_scale=f_scale, tolerance=tolerance,
                                   feasibility_tolerance=feasibility_tolerance)
        grad2, jac2 = scaled.scheme_differences(u, 2.0 * np.asarray(scaled.step, float))  # the step's check
        cert.stationarity_twice_the_step = kkt_certificate(u, grad2, c, jac2, f_scale=f_scale, tolerance=tolerance,
                                                           feasibility_tolerance=feasibility_tolerance).stationarity
        feasible = bool(np.min(c, initial=0.0) >= -feasibility_tolerance)
        violation = float(max(0.0, -np.min(c, initial=0.0)))
        tried.append((dict(zip(sorted(integers), combo)), float(f), feasible, cert.certified))
        candidate = dict(u=u, f=float(f), c=np.asarray(c, float), feasible=feasible, cert=cert,
                         step=(step_for_noise(noise) if differences == "central" else forward_step_for_noise(noise))
                         if step is None else float(step),
                         steps=np.broadcast_to(np.asarray(scaled.step, float), (cont.size,)).copy(),
                         noise=noise, objective_noise=objective_noise, message=message, scaled=scaled,
                         combo=dict(zip(sorted(integers), combo)), grad=grad)
        if kept is None or _rank(feasible, float(f), violation) < _rank(kept["feasible"], kept["f"],
                                                                        float(max(0.0, -np.min(kept["c"], initial=0.0)))):
            kept = candidate
    x = kept["scaled"].to_x(kept["u"])[0]
    gradient_x = np.full(x0.size, np.nan)
    gradient_x[cont] = kept["grad"] / kept["scaled"].width
    steps_x = np.full(x0.size, np.nan)
    steps_x[cont] = kept["steps"]
    cert = kept["cert"]
    # bound multipliers back to problem units (objective units per unit of the parameter)
    mu = np.zeros(x0.size)
    mu[cont] = cert.bound_multipliers / kept["scaled"].width
    cert.bound_multipliers = mu
    cert.lower_bounds = [int(cont[j]) for j in cert.lower_bounds]
    cert.upper_bounds = [int(cont[j]) for j in cert.upper_bounds]
    return PolishResult(x=x, fun=kept["f"], constraints=kept["c"], feasible=kept["feasible"], certificate=cert,
                        iterations=total_iterations, evaluations=counter.evaluations, batches=counter.batches,
                        step=kept["step"], noise=kept["noise"], message=kept["message"], integers=kept["combo"],
                        gradient=gradient_x, tried=tried, objective_noise=kept["objective_noise"], steps=steps_x)


# ----------------------------------------------------------------------------------------------
# The polish phase after a global search: several distinct starts on the search grid, the best one
# again on the full grid
def distinct_starts(positions, costs, violations, lower, upper, count, separation=0.1, integers=()) -> list:
    """Indices of up to ``count`` of the given points (e.g. a swarm's personal bests), best first by
    Deb's rule (feasible by cost, then infeasible by violation), each at least ``separation`` (scaled
    coordinates, largest component over the continuous dimensions) from every one chosen before it."""
    positions = np.atleast_2d(np.asarray(positions, float))
    costs = np.asarray(costs, float)
    violations = np.asarray(violations, float)
    lower = np.asarray(lower, float)
    width = np.asarray(upper, float) - lower
    cont = np.array([j for j in range(positions.shape[1]) if j not in set(integers)], dtype=int)
    infeasible = (violations != 0).astype(int)
    order = np.lexsort((np.arange(costs.size), np.where(infeasible == 1, violations, costs), infeasible))
    chosen = []
    for i in order:
        if not np.isfinite(costs[i]) and infeasible[i] == 0:
            continue
        u = (positions[i, cont] - lower[cont]) / width[cont]
        if all(np.max(np.abs(u - (positions[j, cont] - lower[cont]) / width[cont])) > separation for j in chosen):
            chosen.append(int(i))
        if len(chosen) >= count:
            break
    return chosen


@dataclass
class PhaseResult:
    starts: list  # PolishResult of each start on the search grid
    best_start: int  # index into starts of the one kept
    full: PolishResult  # the kept one polished again on the full grid (the final polish; on the search
    # grid where that is the full grid)
    final: PolishResult  # = full (never worse than chosen.x on the full grid by Deb's rule)
    evaluations: int  # all members, both grids
    full_evaluations: int  # of them on the full grid
    iterations: int  # SLSQP iterations, all polishes


def rank_of(r: PolishResult) -> tuple:
    """Deb's rule as a sort key of a polish result."""
    return _rank(r.feasible, r.fun, float(max(0.0, -np.min(r.constraints, initial=0.0))))


def polish_phase(search_fun: BatchFunction, starts, lower, upper, *, integers=None,
                 full_fun: Optional[BatchFunction] = None, report: Optional[Callable[[str], None]] = None,
                 max_evaluations: Optional[int] = None, final_ftol: float = FINAL_FTOL, final_refine: int = REFINE,
                 search_differences: str = SEARCH_DIFFERENCES, **options) -> PhaseResult:
    """Polish each start on ``search_fun`` (integers enumerated), keep the best by Deb's rule, polish
    it again on ``full_fun`` (the full grid; None: the search grid is the full grid, ``search_fun``
    again) with its integers held, SLSQP's ftol ``final_ftol`` and up to ``final_refine`` restarts
    while the certificate fails (the final polish, whose certificate is reported); ``options`` go
    to ``polish``. ``search_differences``: the finite differences of the starts' polishes and of the best
    one's continuation on the search grid ("forward": n + 1 members per gradient, or "central"); the
    final polish is central. ``max_evaluations``: the whole phase's budget, an equal share for each start,
    the final polish the rest (at least one share)."""
    integers = dict(integers or {})
    starts = list(starts)
    if max_evaluations is not None and len(starts) > 1:  # no more starts than the budget affords
        d = len(np.atleast_1d(lower))
        members = (2 if search_differences == "central" else 1) * (d - len(integers)) + 1  # per gradient
        per_start = MIN_GRADIENTS_PER_START * members * \
            max(1, math.prod(len(v) for v in integers.values()))
        affordable = max(1, int(max_evaluations) // per_start - 1)
        if affordable < len(starts):
            if report:
                report(f"polish: {affordable} of {len(starts)} starts (a budget of {int(max_evaluations)} "
                       f"evaluations affords {MIN_GRADIENTS_PER_START} gradients per start and the full grid)")
            starts = starts[:affordable]
    share = None if max_evaluations is None else max(1, int(max_evaluations) // (len(starts) + 1))
    results = []
    for k, x0 in enumerate(starts):
        r = polish(search_fun, x0, lower, upper, integers=integers, max_evaluations=share,
                   differences=search_differences, **options)
        results.append(r)
        if report:
            report(f"polish {k + 1}/{len(starts)} (search grid): objective {r.fun:.6g}, "
                   f"{'feasible' if r.feasible else 'INFEASIBLE'}, KKT {r.certificate.stationarity:.2g}, "
                   f"{r.evaluations} evaluations, {r.integers}")
    best = min(range(len(results)), key=lambda k: rank_of(results[k]))
    chosen = results[best]
    held = {k: (int(round(chosen.x[k])),) for k in integers}
    tol = options.get("feasibility_tolerance", FEASIBILITY_TOLERANCE)
    used = sum(r.evaluations for r in results)
    if not chosen.message.startswith("Optimization terminated"):  # its share ran out (or its iterations):
        # the best start is continued on the search grid, integers held, with half of what is left
        left = None if max_evaluations is None else max(share, (int(max_evaluations) - used) // 2)
        more = polish(search_fun, chosen.x, lower, upper, integers=held, max_evaluations=left,
                      differences=search_differences, **options)
        used += more.evaluations
        if report:
            report(f"polish {best + 1}/{len(starts)} continued (search grid): objective {more.fun:.6g}, "
                   f"{'feasible' if more.feasible else 'INFEASIBLE'}, KKT {more.certificate.stationarity:.2g}, "
                   f"{more.evaluations} evaluations, SLSQP: {more.message}")
        extra_iterations = more.iterations
        if rank_of(more) <= rank_of(chosen):
            chosen = more
    else:
        extra_iterations = 0
    rest = None if max_evaluations is None else max(share, int(max_evaluations) - used)
    final_options = {k: v for k, v in options.items() if k != "ftol"}
    full = polish(full_fun if full_fun is not None else search_fun, chosen.x, lower, upper, integers=held,
                  margin=FULL_GRID_MARGIN * tol if full_fun is not None else None, max_evaluations=rest,
                  ftol=final_ftol, refine=final_refine, **final_options)
    if report:
        report(f"polish ({'full' if full_fun is not None else 'search = full'} grid): objective {full.fun:.6g}, "
               f"{'feasible' if full.feasible else 'INFEASIBLE'}, "
               f"KKT {full.certificate.stationarity:.2g}, {full.evaluations} evaluations, "
               f"least constraint slack {np.min(full.constraints, initial=np.inf):.3g}, SLSQP: {full.message}")
    final = full  # full starts at chosen.x and keeps it unless better (Deb)
    evaluations = used + full.evaluations
    iterations = sum(r.iterations for r in results) + extra_iterations + full.iterations
    return PhaseResult(starts=results, best_start=best, full=full, final=final, evaluations=evaluations,
                       full_evaluations=full.evaluations, iterations=iterations)
