# The oracle grown until doubling any knob of its search changes TWR50 by less than about 0.01
# (docs/evaluation.md, "How far from converged"), then replanning every hour instead of every half
# hour: within 0.01 of the half-hourly search in every month, at half its CPU. Merged over
# config/config.yaml, it makes the tables' oracle (and so "gap closed") this planner; only the
# oracle's evaluations rerun:
#   snakemake -c2 all --configfile config/config.yaml config/oracle_converged.yaml
# It costs about 14 times the default planner's job time for the demo's 4 058 oracle episodes on
# the 2-core machine (759 s against 53 s at e26f9cf; docs/evaluation.md, "Table 5 against the
# converged oracle"), so the demo keeps the default planner.
eval:
  oracle:
    candidates: 36
    plan_dt_s: 150.0
    horizon_steps: 240
    segments: 4
    beam: 4
    replan_steps: 60
