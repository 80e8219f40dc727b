"""The bundled case files (installed as taichi_flap.cases so that a fresh install can find them)."""
