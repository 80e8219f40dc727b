"""Studies: runs of many conditions or seeds, and the thesis's model studies.

Sets of independent optimisation tasks (one condition x one seed, each writing its own run folder):
`sweep.py` (a case with several flight conditions), `multistart.py` (several seeds, their spread),
run by `executors.py` (in process, local processes) or `dask_executor.py` (Dask, loaded by name);
`executor_timing.py` times one study on each executor (`bench --study`, docs/SCALING.md).

The model studies of thesis 3.3 and 3.4.3: `python -m taichi_flap study {sensitivity,convergence,plunge}`.

- sensitivity (3.4.3, Table 3-9, Figures 3-13, 3-14; `sensitivity.py`): one-at-a-time change of
  each model input by -10, -5, +5, +10 % and its effect on the total force and the power; with
  `--reoptimise`, the change of the optimised kinematics for the two most sensitive inputs.
- convergence (3.3.1, Figure 3-7; `convergence.py`): L/W and P/W against the number of span
  elements and of time steps, normalised by the finest grid, with the observed order of
  convergence and the coarsest grid within a tolerance of the finest (the grid a multi-fidelity
  search may use).
- plunge (3.3.2, Figures 3-9, 3-10; `plunge.py`): lift of the pure-plunge case of Ol et al. over
  the cycle and against the angle of attack, and w_rel and alpha with and without induced flow.

Each study writes a run folder (summary.json, a CSV, figures/) through `results` (atomic writes);
the figures are drawn from those files by `study_plots`. The engine batches kinematic parameter
sets, not models: every changed model input or grid is a separate engine call. `common.py` holds
what the studies share, `cli.py` the command line and the printed summaries.
"""
from .common import DEFAULT_CASES, STUDIES
from .convergence import (CONVERGENCE_SPAN, CONVERGENCE_SPAN_QUICK, CONVERGENCE_STEPS,
    CONVERGENCE_STEPS_QUICK, CONVERGENCE_TOLERANCE_PERCENT, observed_order, run_convergence)
from .plunge import AIR_DYNAMIC_VISCOSITY, AIR_KINEMATIC_VISCOSITY, run_plunge
from .sensitivity import (SENSITIVITY_CHANGES, SENSITIVITY_DEFINITIONS, SENSITIVITY_INPUTS,
    run_sensitivity, sensitivity_screening)
from .cli import main

__all__ = [
    "AIR_DYNAMIC_VISCOSITY", "AIR_KINEMATIC_VISCOSITY", "CONVERGENCE_SPAN", "CONVERGENCE_SPAN_QUICK",
    "CONVERGENCE_STEPS", "CONVERGENCE_STEPS_QUICK", "CONVERGENCE_TOLERANCE_PERCENT", "DEFAULT_CASES",
    "SENSITIVITY_CHANGES", "SENSITIVITY_DEFINITIONS", "SENSITIVITY_INPUTS", "STUDIES", "main", "observed_order",
    "run_convergence", "run_plunge", "run_sensitivity", "sensitivity_screening",
]
