"""hab.report: what a reader sees, the figures and the report's HTML tables.

`plots` draws every figure (one module per stage: winds, score, training, results, experiments);
`html` renders the results tables as the pages of `snakemake --report`.

May import: hab.evaluation, hab.agents, hab.sim, hab.score, hab.winds, hab.sources, hab.core.
"""
