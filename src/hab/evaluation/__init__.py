"""hab.evaluation: the evaluation set and what is computed from its flights.

`episodes` draws the evaluation set and flies every policy over it (per-episode frames); `stats`
holds the paired statistics and the long tables every results table is computed as; `tables`
turns those frames into Table 5 and the per-policy table, `transfer` into the tables of models
flown on other years and regions.

May import: hab.agents, hab.sim, hab.score, hab.winds, hab.sources, hab.core.
"""
