"""A case becomes a run folder: the evaluation and optimisation drivers, the folder itself (atomic
writes, locks, records, checkpoints), the names of its files, its warnings and the work limits."""
