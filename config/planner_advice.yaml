# The DQN observes the forecast planner's advice: the action the planner's plan recommends at each
# decision, one-hot at the end of its observation, in training, validation and every flight
# (hab.agents.planner_advice; docs/training.md, "The forecast planner in training"). Merged over
# config/config.yaml it retrains every model and flies them with the advice:
#   snakemake -c2 all --configfile config/config.yaml config/planner_advice.yaml
# It costs about 3-4 times the demo's training time (the planner searches at every other decision
# of every training balloon) and the planner's time in every DQN flight, so the demo does without.
train:
  planner_advice: true
