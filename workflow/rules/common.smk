# Shared helpers of the workflow. The scripts read the whole config through snakemake.config; each
# job declares, as its `config` param, exactly the config keys its stage reads, so that Snakemake
# reruns what a change affects and nothing else.
import json

from hab.core.layout import BASELINES, ENSEMBLES, LEARNED, Layout

LAYOUT = Layout("results")
SEEDS = list(range(CFG.train.seeds))


def month_logs(stage):
    """Log file pattern of a per-month rule of `stage`."""
    return f"logs/{stage}/{{month}}.log"


def config_keys(*keys):
    """The values of the config `keys` (sections or dotted keys, e.g. "eval.oracle"), as a stable
    JSON string (a job parameter)."""
    return json.dumps(CFG.values(*keys), sort_keys=True, separators=(",", ":"))


# The `hab` command of the Python that runs Snakemake (shell rules need no activated venv).
HAB_CMD = f"{sys.executable} -m hab.cli"


def eval_files(policy, month):
    """The evaluation files of `policy` in `month` (one per training seed for learned policies)."""
    if policy in LEARNED:
        return [str(LAYOUT.evaluation(month, policy, k)) for k in SEEDS]
    return [str(LAYOUT.evaluation(month, policy))]
