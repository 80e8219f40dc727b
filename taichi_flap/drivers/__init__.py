"""What a case's mode runs: an evaluation (`evaluation.run_evaluation`) or an optimisation
(`optimisation.run_optimisation`), from the case to a finished run folder: compute with the engine,
write through taichi_flap.runs, then draw through taichi_flap.figures."""
