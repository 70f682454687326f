"""hab.evaluation: the evaluation set and what is computed from its flights.

`episodes` draws the evaluation set and flies every policy over it (per-episode frames); `tables`
turns those frames into Table 5, the per-policy table and their intervals.

May import: hab.agents, hab.sim, hab.score, hab.winds, hab.sources, hab.core.
"""
