"""Figures drawn from what a run wrote (run folders and result records); never from the engine."""
