"""The bundled case files (installed as taichi_flap.cases so that a fresh install can find them)."""
from importlib import resources
from pathlib import Path


def case_path(name: str) -> Path:
    """A bundled case: the repository's cases/ folder, or the installed copy."""
    here = Path(__file__).resolve().parent / name
    if here.is_file():
        return here
    return Path(str(resources.files("taichi_flap.cases").joinpath(name)))
