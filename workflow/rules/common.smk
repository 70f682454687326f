# Shared helpers of the workflow. The scripts read the whole config through snakemake.config; each
# job declares, as its `config` param, exactly the config keys its stage reads, so that Snakemake
# reruns what a change affects and nothing else.
import json
from pathlib import Path

from hab.core.layout import Layout
from hab.evaluation import registry

LAYOUT = Layout("results")
SEEDS = list(range(CFG.train.seeds))
# The policies by kind (hab.evaluation.registry: one entry per policy).
LEARNED = registry.names("learned")
ENSEMBLES = registry.names("ensemble")
BASELINES = registry.names("baseline")


def month_logs(stage):
    """Log file pattern of a per-month rule of `stage`."""
    return f"logs/{stage}/{{month}}.log"


def beside_curve(name):
    """A training job's folder `name` (checkpoints, tb) beside its learning curve, i.e. in its training
    folder: a function of the job's output, so that a region's module (its outputs prefixed) gets its own."""
    return lambda wildcards, output: str(Path(output.curve).parent / name)


def config_keys(*keys):
    """The values of the config `keys` (sections or dotted keys, e.g. "eval.oracle"), as a stable
    JSON string (a job parameter)."""
    return json.dumps(CFG.values(*keys), sort_keys=True, separators=(",", ":"))


# The `hab` command of the Python that runs Snakemake (shell rules need no activated venv).
HAB_CMD = f"{sys.executable} -m hab.cli"


def eval_files(policy, month, layout=LAYOUT):
    """The evaluation files of `policy` in `month` (one per training seed for learned policies), under
    `layout` (another region's: `hab.core.layout.region_layout`)."""
    return registry.eval_files(policy, month, layout, SEEDS)


def region_transfer_files(layouts):
    """[trained, flown, month, policy, paths]: every region's DQN (its own evaluation files where it
    flies at home, the transfer files elsewhere) and every baseline, on each region's evaluation sets
    (`layouts`: region name -> its results layout, the home region's first)."""
    rows = []
    for flown in layouts:
        for m in MONTHS:
            for trained in layouts:
                paths = (eval_files("dqn", m, layouts[flown]) if trained == flown
                         else [str(LAYOUT.region_transfer_evaluation(trained, flown, m, k)) for k in SEEDS])
                rows.append([trained, flown, m, "dqn", paths])
            rows += [["", flown, m, p, eval_files(p, m, layouts[flown])]
                     for p in EVAL_POLICIES if p in BASELINES]
    return rows


def real_files(key):
    """The files of the real-data folder `real.<key>` of the config (relative to the working
    directory), sorted: the inputs of the real-data check, so a file dropped there reruns it."""
    folder = Path(getattr(CFG.real, key))
    return sorted(str(p) for p in folder.iterdir() if p.is_file()) if folder.is_dir() else []
