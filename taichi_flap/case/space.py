"""The parameter space of an optimisation: which case keys are free (the optimiser's dimensions,
in case units, with their bounds and integer values) and how a point of it becomes the full
parameter vector in SI of each wing pair (the pair's layout, taichi_flap.model.parameters). Part of
reading a case: its rules count the free parameters; the optimisation driver searches over it."""
from __future__ import annotations

import numpy as np

from ..model.parameters import BY_NAME, I_FREQUENCY, PARAMETERS_14
from ..optimise import pso
from .schema import PAIR_NAMES


def _pair_key(pair, key, n_pairs):
    """The key of parameter `key` of wing pair `pair` in OptimiseSettings.fixed / .bounds."""
    return key if n_pairs == 1 else f"{PAIR_NAMES[pair]}.{key}"


HINDWING_FREQUENCY = _pair_key(1, BY_NAME["frequency"].key, 2)


class ParameterSpace:
    """Free parameters (the PSO's dimensions, in case units) <-> the full parameter vector in SI
    (each pair's layout: the 14 parameters of taichi_flap.model.parameters, or a Fourier series whose
    amplitudes/phases or cos/sin coefficients are the dimensions, parameters.PairLayout)."""

    def __init__(self, settings, n_pairs=1, layouts=None):
        self.settings = settings
        self.layouts = tuple(layouts) if layouts else (PARAMETERS_14,) * n_pairs
        self._offsets = np.cumsum([0] + [lay.width for lay in self.layouts])[:-1]
        self._slots = {}  # pair-prefixed key -> (column in the full vector, KinematicParameter)
        for w, layout in enumerate(self.layouts):
            for prm in layout.parameters:
                self._slots[_pair_key(w, prm.key, n_pairs)] = (int(self._offsets[w]) + prm.index, prm)
        keys = list(self._slots)
        # two pairs flapping at one frequency: the hindwing's f follows the forewing's
        self.tie_frequency = n_pairs == 2 and settings.same_frequency
        if self.tie_frequency:
            keys.remove(HINDWING_FREQUENCY)
        self.free = [k for k in keys if k in settings.bounds]
        lower = np.array([settings.bounds[k][0] for k in self.free], float)
        upper = np.array([settings.bounds[k][1] for k in self.free], float)
        integers = {}
        for dimension, key in enumerate(self.free):
            if self._slots[key][1].integer:
                lo, hi = settings.bounds[key]
                integers[dimension] = tuple(range(int(lo), int(hi) + 1))
        self.problem = pso.Problem(lower=lower, upper=upper, integers=integers, names=tuple(self.free))
        base = np.zeros(int(sum(lay.width for lay in self.layouts)))  # case units
        for key, value in settings.fixed.items():
            if self.tie_frequency and key == HINDWING_FREQUENCY:
                continue
            base[self._slots[key][0]] = value
        self._base = base
        self._index = np.array([self._slots[key][0] for key in self.free], dtype=int)

    def to_case_units(self, X) -> np.ndarray:
        """(P, free) -> (P, full width) in case units."""
        X = np.atleast_2d(X)
        out = np.repeat(self._base[None, :], X.shape[0], axis=0)
        out[:, self._index] = X
        if self.tie_frequency:
            out[:, self._offsets[1] + I_FREQUENCY] = out[:, I_FREQUENCY]
        return out

    def to_si(self, X) -> np.ndarray:
        values = self.to_case_units(X)
        return np.concatenate([lay.to_kernel(values[:, o:o + lay.width]) for lay, o in zip(self.layouts, self._offsets)],
                              axis=1)
