"""The two implementations of docs/MODEL.md: the Taichi engine (`taichi_engine.Engine`, the kernels
in `taichi_flap.kernels`) and the plain NumPy reference (`reference`, with its momentum solve in
`reference_momentum`), held to agree to 1e-9. Read reference.py to learn the model, the kernels to
run it."""
from .taichi_engine import Engine  # noqa: F401  (taichi_flap.engine.Engine, docs/API.md)
