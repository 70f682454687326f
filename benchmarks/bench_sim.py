"""Balloon-steps per second of the simulator: `python benchmarks/bench_sim.py [--month M] [--out CSV]`.

The same as `hab bench --only sim`, which holds the code.
"""

from __future__ import annotations

import sys

from hab.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--only", "sim", *sys.argv[1:]]))
