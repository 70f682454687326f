"""hab.core: the base every layer stands on.

Holds the config object (`config`), the error types (`errors`), every results path and the policy
names (`layout`), atomic file writes and checked tables (`io`), seeded generators (`rng`), great-circle
geometry (`geo`), calendar months (`months`), progress bars (`progress`) and numba's source-keyed
cache (`jit`).

May import: nothing of hab outside `hab.core`.
"""
