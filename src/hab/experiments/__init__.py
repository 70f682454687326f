"""hab.experiments: the paper's other findings, beyond Table 5.

`stages` holds the variants, their paths and the stage entry points; `tables` the experiments'
pure tables; `pooled` the all-months model; `importance` the tuning-importance study;
`deviations` the record of each departure from the paper (its elements from the package data file
`hab/data/deviations.yaml`) and what its toggle measured; `quick_toggles` the score and evaluation
toggles measured without a pipeline run.

May import: hab.report, hab.evaluation, hab.agents and every layer below.
"""
