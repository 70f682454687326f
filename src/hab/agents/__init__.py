"""hab.agents: the policies that fly the balloon, and how the learned ones are trained.

Holds the baselines and the DQN policy (`policies`), the oracle planner (`oracle`), batched
rollouts (`rollout`), the training pool (`pool`), learners, checkpoints, validation flights,
training, tuning (`tune`, `studies`) and the training callbacks.

May import: hab.sim, hab.score, hab.winds, hab.sources, hab.core.
"""
