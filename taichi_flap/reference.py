"""The NumPy reference under the name docs/API.md gave it before the package was grouped by role:
`taichi_flap.reference.evaluate` is `taichi_flap.engine.reference.evaluate` (use that name)."""
from .engine.reference import *  # noqa: F401,F403
from .engine.reference import HISTORY_KEYS, OUTPUT_KEYS, PAIR_HISTORY_KEYS, evaluate  # noqa: F401
