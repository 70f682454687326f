# The real-winds profile at the reduced scale of docs/real-winds.md's numbers (2 CPU cores shared
# with other work). After config/tucson.yaml:
#   snakemake -c2 real_winds --configfile config/config.yaml config/tucson.yaml config/tucson_quick.yaml
train:
  # 250 k decisions per model (the demo: 1.25 M), 3 seeds, checkpoints (and validation) every 125 k
  total_timesteps: 250000
  checkpoint_every_steps: 125000
  validation_episodes: 96
eval:
  # counted episodes per month (the demo: 512)
  episodes: 256
