"""Seeded random generators: every draw in hab comes from one of these, never global state."""

from __future__ import annotations

import hashlib

import numpy as np

# The two seeded streams of evaluation episodes (and their simulator noise) of a month. The test
# stream holds the paper's Table 5 episodes: only the pipeline's final evaluation flies it. Every
# design comparison (the variant runner, tuning, best-model selection) scores on validation
# episodes instead, drawn the same way from a stream of their own, so no choice is made on the
# episodes that are reported.
TEST_STREAM = "eval"
VALIDATION_STREAM = "validation"


def _key_int(key: object) -> int:
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool) and key >= 0:
        return int(key)
    digest = hashlib.sha256(str(key).encode()).digest()
    return int.from_bytes(digest[:8], "little")


def generator(seed: int, *keys: object) -> np.random.Generator:
    """A `numpy.random.Generator` for `seed` and a path of keys (strings or ints).

    The same seed and keys always give the same stream, independent of call order, so a
    product (a station's ascent, a month's episodes) draws the same numbers whatever else ran.
    """
    return np.random.default_rng(np.random.SeedSequence([int(seed), *(_key_int(k) for k in keys)]))
