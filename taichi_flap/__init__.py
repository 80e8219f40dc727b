"""taichi_flap: quasi-steady BEMT models of insect flapping flight (Faisal 2016), batched in Taichi."""

__version__ = "0.1.0"
