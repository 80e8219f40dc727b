"""Taichi kernels of taichi_flap (installed as ``taichi_flap.kernels``).

Pure numerics: arrays in, arrays out. Nothing here reads a case, a file or the optimiser.
"""
