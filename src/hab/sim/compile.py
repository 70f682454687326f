"""Compile (or load from numba's cache) every JIT kernel of the simulator and the wind readers.

The kernels are compiled on first use and cached (`cache=True`, keyed by their sources:
`hab.core.jit`). Running
this once before a parallel test run (`make test` does) means the test workers load the cache
instead of each compiling the same kernels at the same time:

    python -m hab.sim.compile
"""

from __future__ import annotations

import time

import numpy as np


def compile_kernels() -> float:
    """Run every cached kernel once on small random cubes; returns the seconds it took."""
    from hab.core.config import SimConfig
    from hab.sim import cubes
    from hab.sim.core import BatchSimulator

    t0 = time.perf_counter()
    synthetic, forecast = cubes.random(n_times=12)
    sim = BatchSimulator(synthetic, forecast, SimConfig(), 4, np.random.default_rng(0))
    sim.reset()
    sim.step(np.array([0, 1, 2, 1]))
    pts = np.zeros(4)
    synthetic.wind(pts, np.full(4, 20000.0), np.full(4, 33.0), np.full(4, -111.0))
    forecast.column(pts, np.full(4, 33.0), np.full(4, -111.0))
    return time.perf_counter() - t0


def main() -> None:
    """Entry point of `python -m hab.sim.compile`."""
    print(f"hab: simulator kernels ready in {compile_kernels():.1f} s")


if __name__ == "__main__":
    main()
