# The oracle grown until doubling any knob of its search changes TWR50 by less than about 0.01
# (docs/evaluation.md, "How far from converged"). Merged over config/config.yaml, it makes the
# tables' oracle (and so "gap closed") this planner; only the oracle's evaluations rerun:
#   snakemake -c2 all --configfile config/config.yaml config/oracle_converged.yaml
# It costs about 35 times the default planner's CPU: 1 284 s against 36 s for the demo's 4 058
# oracle episodes on the 2-core machine (151475f), so the demo keeps the default planner.
eval:
  oracle:
    candidates: 36
    plan_dt_s: 150.0
    horizon_steps: 240
    segments: 4
    beam: 4
