"""The run folder: claimed and locked (`folder`), written atomically (`files`), its file names
(`names`), optimisation checkpoints (`checkpoint`), the warnings and undefined figures of what a
run produced (`warnings`, `validity`), the work limits (`workload`) and the terminal progress line
(`progress`). The drivers that fill a folder are in taichi_flap.drivers."""
