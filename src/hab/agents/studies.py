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

from hab.core.config import Config

# Train settings that are not what a seed's model is: how many seeds, where and how fast it runs.
NOT_MODEL_TRAIN_KEYS = ("seeds", "device", "torch_threads")


def model_keys(cfg: Config) -> tuple[str, ...]:
    """The config keys (sections or dotted keys, `Config.values`) a trained model depends on."""
    return ("seed", "source", "sim", "score.n_bins", "score.min_speed_ms", "score.lookup_hours",
            "winds.time_interpolation",
            *(f"train.{k}" for k in cfg.to_dict()["train"] if k not in NOT_MODEL_TRAIN_KEYS))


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

# What a trial's result depends on: these sections, less the study's size and storage and the
# settings of how fast (not what) training runs.
STUDY_SECTIONS = ("source", "seed", "region", "stations", "offline", "winds", "score", "sim", "train", "tune")
NOT_IN_STUDY = {"tune": ("trials", "storage"), "train": ("seeds", "device", "torch_threads"), "sim": ("threads",)}


def study_name(cfg: Config, month: str, prefix: str = "hab-dqn") -> str:
    """`month`'s study under `cfg`: PREFIX-MONTH-HASH, HASH (12 hex digits) of every setting a
    trial's result depends on (`STUDY_SECTIONS` less `NOT_IN_STUDY`, and `SEARCH_SPACE`). A changed setting starts a new
    study instead of continuing one whose trials ran under the old one; more `tune.trials`
    continue the same study."""
    data = cfg.to_dict()
    kept: dict = {k: data[k] for k in STUDY_SECTIONS}
    for section, keys in NOT_IN_STUDY.items():
        for key in keys:
            kept[section].pop(key, None)
    kept["search_space"] = SEARCH_SPACE
    blob = json.dumps(kept, sort_keys=True, separators=(",", ":")).encode()
    return f"{prefix}-{month}-{hashlib.sha256(blob).hexdigest()[:12]}"
