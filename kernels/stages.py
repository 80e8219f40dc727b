"""Stage kernel for the microbenchmarks: the kinematics of `evaluate_swarm` alone, with the same
`ti.func`s (the other stages are timed as differences of whole evaluations, taichi_flap/tools/bench.py).

It writes one checksum per (particle, step), so the compiler cannot drop the work."""
import taichi as ti

from .bemt import read_parameters, read_readings, step_kinematics


@ti.kernel
def kinematics_only(params: ti.types.ndarray(), n_time: ti.i32, opts: ti.types.ndarray(),
                    out: ti.types.ndarray()):
    """Angles, finite-difference (or exact) rates and span-vector derivatives per time step."""
    n_particles = params.shape[0]
    readings = read_readings(opts)
    for idx in range(n_particles * n_time):
        p = idx // n_time
        i = idx % n_time
        kin = step_kinematics(read_parameters(params, p, 0), i, n_time, readings)
        out[p, i] = (kin.phi + kin.theta + kin.eta + kin.dphi + kin.dtheta + kin.deta + kin.ddeta + kin.e_hat.sum()
                     + kin.span_velocity.sum() + kin.span_acceleration.sum())
