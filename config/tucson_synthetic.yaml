# The real-winds profile with the paper's perfect forecast (the truth at the forecast levels) as the
# observation, in place of persistence. After config/tucson.yaml (and config/tucson_quick.yaml):
#   snakemake -c2 real_winds --configfile config/config.yaml config/tucson.yaml config/tucson_synthetic.yaml
# Its tables and figure are results/tables/real_twr50_synthetic*.csv, results/figures/real_twr50_synthetic.png.
real_winds:
  forecast: synthetic
