"""Names of Optuna studies: one per month and per set of settings a trial's result depends on.

A study in an RDB storage is continued by every worker and every rerun that names it. Naming it
by a hash of what its trials depend on means a changed setting starts a new study instead of
adding trials run under the new setting to ones run under the old (light: the Snakefile imports it).
"""

from __future__ import annotations

import hashlib
import json

from hab.config import Config

# What a trial's result depends on: these sections, less the study's size and storage and the
# settings of how fast (not what) training runs.
STUDY_SECTIONS = ("source", "seed", "region", "stations", "offline", "winds", "score", "sim", "train", "tune")
NOT_IN_STUDY = {"tune": ("trials", "storage"), "train": ("seeds", "device", "torch_threads"), "sim": ("threads",)}


def study_name(cfg: Config, month: str, prefix: str = "hab-dqn") -> str:
    """`month`'s study under `cfg`: PREFIX-MONTH-HASH, HASH (12 hex digits) of every setting a
    trial's result depends on (`STUDY_SECTIONS` less `NOT_IN_STUDY`). A changed setting starts a new
    study instead of continuing one whose trials ran under the old one; more `tune.trials`
    continue the same study."""
    data = cfg.to_dict()
    kept = {k: data[k] for k in STUDY_SECTIONS}
    for section, keys in NOT_IN_STUDY.items():
        for key in keys:
            kept[section].pop(key, None)
    blob = json.dumps(kept, sort_keys=True, separators=(",", ":")).encode()
    return f"{prefix}-{month}-{hashlib.sha256(blob).hexdigest()[:12]}"
