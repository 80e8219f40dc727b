"""Optimisers over a batch objective: they know nothing of aerodynamics and write no file (the caller
saves their state through a callback)."""
