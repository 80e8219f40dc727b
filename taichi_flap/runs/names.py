"""The names of what a run folder holds (docs/OUTPUTS.md documents each file, column and key).

One rule for the wing pairs everywhere: a per-pair column or key of a two-pair run carries the
pair's name as a prefix, `forewing.` or `hindwing.` (as the case files and summary.json write
them); a one-pair run has no prefix; totals over the pairs never have one. Units are suffixes
(`_deg`, `_m_s`, `_W_per_kg`, `_N`, `_over_R`, ...); a name without one is dimensionless.
"""
from __future__ import annotations

TIME_HISTORY = "time_history.csv"  # an evaluation: one row per time step of the cycle
ITERATION_HISTORY = "iteration_history.csv"  # an optimisation: one row per PSO iteration
SPANWISE = "spanwise.npz"  # an evaluation: per-element distributions (taichi_flap.drivers.spanwise)
SWEEP_TABLE = "sweep.csv"  # a sweep: one row per condition
PAIR_NAMES = ("forewing", "hindwing")


def pair_prefix(pair: int, n_pairs: int) -> str:
    """'' for a one-pair run, 'forewing.' / 'hindwing.' for pair 0 / 1 of a two-pair run."""
    return "" if n_pairs == 1 else f"{PAIR_NAMES[pair]}."


def pair_column(name: str, pair: int, n_pairs: int) -> str:
    return pair_prefix(pair, n_pairs) + name


def flat_by_pair(nested: dict) -> dict:
    """{'forewing': {key: v}, 'hindwing': {...}} -> {'forewing.key': v, ...} (the keys of
    summary['free_parameters']); a one-pair mapping is returned as it is."""
    if not any(k in PAIR_NAMES and isinstance(v, dict) for k, v in nested.items()):
        return dict(nested)
    return {f"{pair}.{key}": v for pair, sub in nested.items() for key, v in sub.items()}
