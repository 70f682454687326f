"""hab.experiments: the paper's other findings, beyond Table 5.

`stages` holds the variants, their paths and the stage entry points; `tables` the experiments'
pure tables; `pooled` the all-months model; `importance` the tuning-importance study;
`deviations` the measured effect of each departure from the paper.

May import: hab.report, hab.evaluation, hab.agents and every layer below.
"""
