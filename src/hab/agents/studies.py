"""What a trained model depends on, what an Optuna study searches, and the study's name.

`model_keys` is the one list of the config keys a month's trained model depends on: the train
rule's rerun tracking, a checkpoint's fingerprint (may it resume?) and the tuning rules read it.

A study in an RDB storage is continued by every worker and every rerun that names it. Naming it
by a hash of what its trials depend on (the settings and the search space) means a change starts a
new study instead of adding trials run under the new setting to ones run under the old (Optuna also
refuses a categorical parameter whose choices changed). Light: the Snakefile imports it.
"""

from __future__ import annotations

import hashlib
import json

from hab.core.config import Config, keys_with

# The keys of the `model` and `study` roles (hab.core.config.ROLES, on the config's fields).
MODEL_KEYS = keys_with("model")
_STUDY_KEYS = keys_with("study")


def model_keys(cfg: Config) -> tuple[str, ...]:
    """The config keys (sections or dotted keys, `Config.values`) a trained model depends on: those of
    the `model` role (`MODEL_KEYS`), and the forecast planner's settings where the planner teaches or
    advises it (`train.teacher_decisions`, `train.planner_advice`)."""
    if cfg.train.teacher_decisions > 0 or cfg.train.planner_advice:
        return (*MODEL_KEYS, "eval.forecast_planner")
    return MODEL_KEYS


# The named networks a study chooses from (train.dqn.net_arch).
NET_ARCHS = {"small": [64, 64], "medium": [128, 128], "large": [256, 256], "paper": [512, 512, 256]}

# The DQN hyperparameters a study searches: name -> ("float", low, high, log scale) or
# ("categorical", choices). gamma spans the horizons of one-minute (0.995-0.999) and ten-minute
# (0.9-0.95) decisions; target_update_interval counts decisions.
SEARCH_SPACE: dict[str, tuple] = {
    "learning_rate": ("float", 1e-5, 1e-3, True),
    "exploration_initial_eps": ("float", 0.2, 1.0, False),
    "exploration_final_eps": ("float", 0.02, 0.25, False),
    "exploration_fraction": ("float", 0.1, 0.6, False),
    "net_arch": ("categorical", tuple(NET_ARCHS)),
    "batch_size": ("categorical", (64, 128, 256, 512)),
    "train_freq": ("categorical", (1, 2, 4, 8, 16)),
    "gamma": ("categorical", (0.9, 0.95, 0.98, 0.99, 0.995, 0.999)),
    "target_update_interval": ("categorical", (1000, 4000, 10000, 30000)),
}

# What a trial's result depends on: the sections holding keys of the `study` role, less their keys
# without it (the study's size and storage, the training seeds, how fast training runs).
STUDY_SECTIONS = tuple(dict.fromkeys(k.split(".")[0] for k in _STUDY_KEYS))
NOT_IN_STUDY = tuple(k for k in keys_with("study", False) if k.split(".")[0] in STUDY_SECTIONS)


def study_name(cfg: Config, month: str, prefix: str = "hab-dqn") -> str:
    """`month`'s study under `cfg`: PREFIX-MONTH-HASH, HASH (12 hex digits) of every setting a
    trial's result depends on (`STUDY_SECTIONS` less `NOT_IN_STUDY`, and `SEARCH_SPACE`). A changed setting starts a new
    study instead of continuing one whose trials ran under the old one; more `tune.trials`
    continue the same study."""
    data = cfg.values()
    kept: dict = {k: data[k] for k in STUDY_SECTIONS}
    for key in NOT_IN_STUDY:
        section, name = key.split(".", 1)
        kept[section].pop(name)
    kept["search_space"] = SEARCH_SPACE
    blob = json.dumps(kept, sort_keys=True, separators=(",", ":")).encode()
    return f"{prefix}-{month}-{hashlib.sha256(blob).hexdigest()[:12]}"
