"""Run every benchmark and write one CSV: `python -m benchmarks.run [--month M] [--out CSV]`.

The same as `hab bench --out results/benchmarks/sim.csv`, which holds the code; later options win.
"""

from __future__ import annotations

import sys

from hab.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--out", "results/benchmarks/sim.csv", *sys.argv[1:]]))
