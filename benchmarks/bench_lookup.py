"""Wind lookups per second: `python benchmarks/bench_lookup.py [--month M] [--out CSV]`.

The same as `hab bench --only lookup`, which holds the code.
"""

from __future__ import annotations

import sys

from hab.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--only", "lookup", *sys.argv[1:]]))
