#!/usr/bin/python3
"""Benchmark (not a test): the cost of reading a particle field of a large
simulation into numpy.  A 1000 x 1000 lattice (1e6 particles) is created and
advanced one step; then the stress field (1e6 x 4 float64, 32 MB) is read
repeatedly, into a new array each time and into one reused array (out=),
and the best and median times are printed.  The library copies straight
into the numpy buffer (sphsoil_sim_get_field); nothing else is copied.

    PYTHONPATH=python /usr/bin/python3 python/bench/bench_field.py [--side 1000] [--repeat 30]
"""

import argparse
import statistics
import time

import numpy as np

import sphsoil


def lattice_case(side):
    """side x side soil particles of spacing 0.01 m resting on two fixed rows
    (the base), under gravity."""
    dx = 0.01
    return {
        "schema_version": 1,
        "name": f"lattice_{side}x{side}",
        "lattice": {"dx": dx, "offset": [0, 0], "h_over_dx": 1.5},
        "materials": [{"name": "soil", "model": "mohr_coulomb", "density": 1800, "young": 1.0e7,
                       "poisson": 0.3, "cohesion": 1.0e4, "friction_angle": 30,
                       "dilatancy_angle": 10}],
        "bodies": [
            {"name": "block", "material": "soil", "kind": "soil",
             "shape": {"type": "rectangle", "min": [-0.5 * dx, -0.5 * dx],
                       "max": [(side - 0.5) * dx, (side - 2.5) * dx]}},
            {"name": "base", "material": "soil", "kind": "fixed",
             "shape": {"type": "rectangle", "min": [-0.5 * dx, -2.5 * dx],
                       "max": [(side - 0.5) * dx, -0.5 * dx]}},
        ],
        "stages": [{"name": "settle", "duration": 1.0, "gravity": [0, -9.81]}],
    }


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--side", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    t0 = time.perf_counter()
    case = sphsoil.Case.from_dict(lattice_case(a.side))
    sim = sphsoil.Simulation(case, threads=a.threads)
    t_create = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.advance(max_steps=1)
    t_step = time.perf_counter() - t0
    n = sim.particle_count
    print(f"{n} particles (created in {t_create:.1f} s, one step in {t_step:.1f} s); "
          f"sphsoil {sphsoil.library_version} at {sphsoil.library_path}")
    buf = np.empty((n, 4))
    sim.field("stress", out=buf)  # touch the pages once
    assert np.array_equal(sim.field("stress"), buf)
    for label, fn in [("stress, new array", lambda: sim.field("stress")),
                      ("stress, reused array (out=)", lambda: sim.field("stress", out=buf)),
                      ("density, new array", lambda: sim.field("density"))]:
        best, med = timed(fn, a.repeat)
        print(f"  {label:30s} best {1e3 * best:6.2f} ms  median {1e3 * med:6.2f} ms")
    other = np.empty_like(buf)
    other[...] = 0.0
    copy_best, copy_med = timed(lambda: np.copyto(other, buf), a.repeat)
    print(f"  {'(numpy copy of the 32 MB)':30s} best {1e3 * copy_best:6.2f} ms  "
          f"median {1e3 * copy_med:6.2f} ms")


if __name__ == "__main__":
    main()
