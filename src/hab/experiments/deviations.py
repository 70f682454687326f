"""The record of departures from the paper: `python -m hab.experiments.deviations`.

`ELEMENTS` holds every element of docs/deviations.md: the paper's value (and where in the paper),
the authors' (and the file), hab's default and why, and the toggle that measures it or why there
is none. Every row of `TOGGLES` is a config overlay that switches hab's default to the paper's or
the authors' value. Each runs the pipeline in its own folder under `results/deviations/<name>/`
with the same seeds, reusing from the default run whatever the change does not touch:

- `score`: only the forecast-score samples and Tables 3-4 are rebuilt (cubes reused);
- `eval`: the cubes and the default's trained models are reused, the DQN is re-evaluated (the
  change acts on the environment or the evaluation, not on what the learner saw);
- `train`: the cubes are reused, the models retrained and re-evaluated;
- `winds`: everything from the soundings on is rebuilt.

The default itself runs in `results/deviations/default/` (trained there, `--default-seeds`
seeds, unless the base run has models). The record, `results/tables/deviations.csv`, has one row
per element; a measured one holds per month the default's and the toggle's mean over training
seeds (Table 5's DQN TWR50 on the counted episodes, or the Tables 3-4 column it changes), the
effect (toggled minus default) and its 95 % interval over the training seeds, and the commit each
folder was built at. `--doc docs/deviations.md` writes the doc's generated block from that CSV;
`--table-only` runs nothing. `--only NAME ...` runs some toggles. A toggle's folder keeps its
Snakemake state: a rerun rebuilds only what changed since.

Why one module: most of its length is `ELEMENTS`, the record's data (one entry per departure),
and an element, its toggle, the CSV row it measures and the doc cell it renders change together;
split over files, a new departure would need edits in three places that no test ties together.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
import yaml

from hab.core.config import load_config
from hab.core.io import atomic_path, write_text_atomic


@dataclass(frozen=True)
class Toggle:
    """One deviation: its name, the overlay that switches it to the authors' choice, and what it touches."""

    name: str
    overlay: dict[str, Any]
    scope: str  # score | eval | train | winds
    note: str = ""
    reuse: tuple[str, ...] = field(default=())
    # the number its effect is read on: the DQN's Table 5 mean TWR50 (counted episodes), or a
    # Table 3-4 column of the forecast-score tables for a toggle that changes only those
    metric: str = "dqn_twr50"
    # why it has not been run where that is its cost (the record says so beside the command)
    cost: str = ""


TOGGLES: tuple[Toggle, ...] = (
    Toggle("fs_lookups", {"score": {"lookup_hours": [0, 6, 12, 18]}}, "eval",
           "forecast score from 4 lookups at 0/6/12/18 h; changes which episodes count"),
    Toggle("table4_filter", {"score": {"table_filter": "forecast"}}, "score", "Table 4 filtered on the ERA5 score",
           metric="synthetic_mean"),
    Toggle("sigma_cells", {"winds": {"smoothing_sigma_cells": 12}}, "winds", "sigma 12 cells of 0.25 deg"),
    Toggle("time_previous", {"winds": {"time_interpolation": "previous"}}, "eval",
           "piecewise-constant time lookups of both cubes"),
    Toggle("stay_noise_0", {"sim": {"stay_ms": {"mean": 0.0, "sd": 0.0}}}, "eval", "stay exactly 0 m/s"),
    Toggle("arena_300", {"sim": {"arena_km": 300.0}}, "eval", "a 300 km arena (+/- 150 km)"),
    Toggle("ceiling_25500", {"sim": {"altitude_max_m": 25500.0}}, "eval", "altitude ceiling 25.5 km"),
    Toggle("eval_epsilon", {"eval": {"dqn_epsilon": 0.1}}, "eval", "epsilon-greedy evaluation at 0.1"),
    Toggle("cliff_authors", {"sim": {"c_cliff": 0.8, "cliff_base": math.e}}, "train",
           "cliff 0.8 exp(-(d - 50) / 100 km)"),
    Toggle("time_limit_terminate", {"sim": {"time_limit": "terminate"}}, "train", "no bootstrap at the 20 h limit"),
    Toggle("exploration_authors", {"train": {"dqn": {"exploration_initial_eps": 0.75, "exploration_fraction": 0.25}}},
           "train", "epsilon 0.75 -> 0.1 over 25 %"),
    Toggle("target_125k", {"train": {"dqn": {"target_update_interval": 125000}}}, "train",
           "target network every 125 000 env steps"),
    Toggle("no_select_best", {"train": {"select_best": False}}, "train", "keep the last model"),
    Toggle("control_interval_paper", {"sim": {"control_interval_steps": 1}}, "train",
           "a decision every 60 s step (the paper), not every 10 minutes"),
    Toggle("observation_paper", {"sim": {"observation": "paper"}}, "train",
           "Table 2's observation, without the decision history"),
    Toggle("lr_paper", {"train": {"dqn": {"learning_rate": 1e-4}}}, "train",
           "learning rate 1e-4, the top of the paper's best range"),
    Toggle("net_authors", {"train": {"dqn": {"net_arch": [75, 275, 500, 500, 425, 500, 125, 250]}}}, "train",
           "the authors' 8-layer network",
           cost="its gradient steps take about 10x the default network's on CPU (docs/training.md, the paper "
                "profile's throughput), and the learner is about two thirds of a training, so one seed of the "
                "four months would take some 40 CPU-minutes more than the other training toggles (an estimate, "
                "not a run); a machine with a GPU or more cores"),
    Toggle("threshold_authors", {"train": {"score_threshold": 0.8, "curriculum_final_threshold": 0.01,
                                           "curriculum_fraction": 1.0}}, "train",
           "training threshold falling 0.8 -> 0.01 over training"),
)

TOGGLE_BY_NAME: dict[str, Toggle] = {t.name: t for t in TOGGLES}


# -- the record: one row per element of docs/deviations.md ---------------------------------------


@dataclass(frozen=True)
class Element:
    """One difference from the paper or the authors' code: what each says, hab's choice and why,
    and the toggle that measures it (a name in TOGGLES) or why there is none."""

    element: str
    paper: str  # the paper's value and where in the paper it stands
    authors: str  # the authors' value and the file @ commit it was read in
    hab: str  # hab's default (config/config.yaml)
    why: str
    toggle: str | None = None
    not_toggled: str = ""


RL = "RL-HAB"
ELEMENTS: tuple[Element, ...] = (
    Element("Decision interval", "an action every 60 s step (Sec. 2.1 'a resolution of 1 minute'; Sec. 2.3 the 60-second time step)",
            f"an action every 60 s step ({RL} `env/config/env_config.py` @ cb03aa2b, dt 60)",
            "a decision every 10 steps (`sim.control_interval_steps: 10`), held in between",
            "at the demo budget of 1 M decisions one-minute decisions learned less (docs/training.md); "
            "config/paper.yaml decides every step", "control_interval_paper"),
    Element("Observation", "Table 2: altitude, distance, bearing, the forecast's wind column (24 entries at 7 levels)",
            f"Table 2's entries in raw units ({RL} `env/RLHAB_gym_DUAL.py` @ cb03aa2b)",
            "`sim.observation: history`: Table 2 and, for the last 4 decisions, the action and the measured "
            "ground velocity and altitude", "the measured velocity is what a balloon's GPS gives; it lifted the DQN "
            "above greedy in every month (docs/training.md); config/paper.yaml keeps Table 2", "observation_paper"),
    Element("Learning rate", "best models between 1e-5 and 1e-4 (Sec. 2.6)",
            f"3e-5 ({RL} `env/train-DQN.py` @ e601c923)", "5e-4",
            "31 k gradient steps per demo model; 2.5e-4 was short of budget (docs/training.md); "
            "config/paper.yaml 3e-5", "lr_paper"),
    Element("Training score threshold (demo)", "'only done on forecasts with decent wind diversity' (Sec. 2.6), no number",
            f"0.01 ({RL} `env/config/env_config.py` @ cb03aa2b), a decay 0.8 -> 0.01 over training "
            f"(`env/train-DQN.py` @ e601c923, `callbacks/ForecastScoreDecayCallback.py`)",
            "> 0 (`train.score_threshold: 0.0`: score-0 episodes rejected, as the authors' 0.01)",
            "a higher threshold leaves the low-score months few episodes (docs/training.md)",
            "threshold_authors"),
    Element("Training and validation threshold of config/paper.yaml", "no number (Sec. 2.6, as above)",
            "a decay 0.8 -> 0.01 over training (`env/train-DQN.py` @ e601c923)",
            "config/paper.yaml: `train.score_threshold: 0.8` falling to 0.01 over training (the authors')",
            "the text gives no number, so the profile takes the authors'; hab's validation episodes "
            "(best-checkpoint selection) are drawn above `train.score_threshold`, i.e. above 0.8, where "
            "the authors have no validation; a month with no candidate window above 0.8 stops training "
            "(the authors' reset would redraw until one)", None,
            "a paper-scale setting (150 M steps per model); the demo's own threshold is the row above"),
    Element("Reported DQN", "one 'best-performing preliminary DQN model' (Sec. 4.2)",
            "one model per month, the last checkpoint", "the mean over 3 training seeds of each seed's "
            "best-validating checkpoint (`train.seeds: 3`, `train.select_best`), with a t interval over the seeds",
            "one seed cannot separate a setting from the seed's luck (docs/training.md has the seed spread)", None,
            "the seeds are the measurement's noise, not a setting: every effect below is read against them"),
    Element("Best model", "'our best-performing preliminary DQN model' (Sec. 4.2)", "the last model",
            "best-validating checkpoint (`train.select_best: true`)", "the demo policy oscillates late "
            "(docs/training.md)", "no_select_best"),
    Element("Hyperparameters from Optuna", "'We used Optuna ... to train our initial models' (Sec. 2.6)",
            f"a study script ({RL} `env3d/optuna_tune_params.py` @ d0c3de4b); the released training uses fixed values",
            "fixed values in config/config.yaml; `snakemake tuned` trains with a study's best, beside, not instead",
            "a study of the paper's size does not fit the demo; the reported models are the fixed-setting ones",
            None, "the tuned models are their own policy (`dqn_tuned` in results/tables/policies.csv)"),
    Element("ERA5 times", "synthetic winds at 00Z/12Z relabelled 3 h apart (Sec. 3); ERA5's times not stated",
            f"ERA5 cut to 00Z/12Z and relabelled 3 h apart with the synthetic cube ({RL} "
            "`env/forecast_processing/forecast.py` @ 2638d69a, `drop_era5_months`, `TIMEWARP`)",
            "ERA5 fetched at 00Z/12Z only (`soundings.hours_utc`), relabelled with the soundings (`winds.timewarp_hours: 3`)",
            "ERA5 and the synthetic cube stay the same time apart, as the authors' code", None,
            "hab does what the authors' code does; hourly ERA5 would need a new download and a new warp"),
    Element("Euclidean reward", "|Delta| inside rho (Eq. 4), a reward growing with the distance",
            f"2 at the target to 1 at rho, linear: 2 - d / rho ({RL} `env/rewards.py` @ 247d9e4c, `reward_euclidian`)",
            "2 - d / rho inside rho (`sim.reward: euclidean`)",
            "|Delta| would reward leaving the station (docs/simulator.md)", None,
            "hab's reading is the authors' code; not the main pipeline's reward (the rewards experiment trains it)"),
    Element("Replay buffer and learning_starts", "silent",
            f"buffer 500 000 ({RL} `env/train-DQN.py` @ e601c923); learning_starts not set: SB3's default 100",
            "buffer 500 000, learning_starts 2 500 decisions", "the authors' buffer; learning_starts is hab's "
            "own choice (about 39 decisions of each of the 64 balloons before the first update)", None,
            "no source to measure against beyond the authors' buffer, which hab uses; learning_starts is "
            "0.25 % of the demo's decisions"),
    Element("Network", "silent ('Optuna')", f"[75, 275, 500, 500, 425, 500, 125, 250] ({RL} `env/train-DQN.py` @ e601c923)",
            "[128, 128]", "the demo budget; config/paper.yaml the authors'", "net_authors"),
    Element("gamma", "silent", f"0.95 ({RL} `env/train-DQN.py` @ e601c923)", "0.95", "the authors' value", None,
            "hab's default is the authors' value"),
    Element("Target update", "silent", f"every 125 000 env steps ({RL} `env/train-DQN.py` @ e601c923)",
            "every 4 000 decisions (125 gradient steps at 64 balloons and 2 per vec step)",
            "at 1 M demo decisions 125 000 gives 8 copies", "target_125k"),
    Element("Exploration", "25-50 % down to 10-20 % over about a third (Sec. 2.6)",
            f"0.75 -> 0.1 over 25 % ({RL} `env/train-DQN.py` @ e601c923)", "0.5 -> 0.1 over 33 %",
            "inside the paper's range", "exploration_authors"),
    Element("Forecast-score time sampling", "FS 'averaged across multiple time steps' (Sec. 4.1)",
            f"4 lookups at 0/6/12/18 h, opposing levels / (levels x 4) ({RL} "
            "`env/forecast_processing/ForecastClassifier.py` @ 199d6f93)",
            "every (warped) snapshot of the window", "uses every forecast the balloon flies in", "fs_lookups"),
    Element("Table 4's filter", "'the filtered distributions' of each model (Sec. 4.1, Table 4)",
            "the ERA5 score > 0 filters all columns (evaluation/heatmap scripts)",
            "each column over its own samples > 0", "the paper's text", "table4_filter"),
    Element("Minimum wind speed in the score", "none stated (Sec. 4.1, Eqs. 5-7)",
            f"none ({RL} `env/forecast_processing/ForecastClassifier.py` @ 199d6f93)", "0 m/s",
            "as the paper and the authors", None,
            "hab's 0 is the paper's and the authors'; RadioWinds' 4 kt belongs to another analysis"),
    Element("Smoothing sigma", "'Gaussian smoothing' (Sec. 3), no sigma",
            "12 grid cells of 0.25 deg, about 330 km (SynthWinds `SynthWinds-TRISTAN.ipynb` @ 1361b3a5)",
            "60 km", "330 km smooths most station-to-station structure away (docs/synthetic-winds.md)", "sigma_cells"),
    Element("Time interpolation of the cubes", "silent",
            f"a floored index, piecewise constant ({RL} `env/forecast_processing/forecast.py` @ 2638d69a)",
            "linear in time", "winds do not jump every 3 warped hours", "time_previous"),
    Element("Stay action", "0.00 +/- 1.25 m/s (Table 1)", f"exactly 0 m/s ({RL} `env/RLHAB_gym_DUAL.py` @ cb03aa2b)",
            "0 +/- 1.25 m/s", "the paper's Table 1", "stay_noise_0"),
    Element("Reward cliff", "c_cliff 2^(-(d - rho)/tau) (Eqs. 2-4)",
            f"0.4 * 2 * exp(-(d - 50 km)/tau), tau 100 km ({RL} `env/rewards.py` @ 247d9e4c, "
            "`env/RLHAB_gym_DUAL.py` @ cb03aa2b)",
            "0.4 * 2^(-(d - 50)/100 km)", "the paper's equations", "cliff_authors"),
    Element("Time limit", "20 h episodes (Sec. 2.1), nothing on the end's target", f"`terminated=True` at the limit ({RL} `env/balloon.py` @ 199d6f93)",
            "truncated: SB3 bootstraps", "the limit is not a state of the world (Pardo et al. 2018)",
            "time_limit_terminate"),
    Element("Arena", "150 x 150 x 10 km (Sec. 2.1)",
            f"+/- 150 km around the station ({RL} `env/config/env_config.py` @ cb03aa2b, rel_dist)",
            "150 km", "the paper's text", "arena_300"),
    Element("Altitude range", "15-25 km (Table 2)", f"15 000-25 500 m ({RL} `env/config/env_config.py` @ cb03aa2b)",
            "15 000-25 000 m", "the paper's Table 2", "ceiling_25500"),
    Element("Evaluation episodes", "5 000 per month (Sec. 4.2)", "5 000 (evaluation scripts)",
            "512 counted (forecast score > 0) per month; config/paper.yaml 5 000", "the demo budget", None,
            "the count sets the interval's width, not what is estimated; config/paper.yaml flies 5 000"),
    Element("Greedy vs epsilon-greedy evaluation", "silent",
            f"`deterministic=False`: epsilon-greedy at 0.1 ({RL} `evaluation/evaluate_twr_DUAL.py` @ 1af3eff4)",
            "greedy", "a policy's score should not include exploration noise", "eval_epsilon"),
    Element("Observation scaling", "Table 2 (ranges only)", "raw units (m, m, rad)",
            "each entry scaled to about [-1, 1]", "an MLP learns faster on scaled inputs", None,
            "no config key: raw inputs would need their own tuning to be a fair comparison"),
    Element("Synthetic empty bins", "'linear interpolation from the nearest filled bins' (Sec. 3)", "rows without data dropped, no fill found",
            "linear fill in height between measured bins", "the paper's text", None,
            "hab follows the paper's text; the authors' code has no fill to switch to"),
)

REPO = Path(__file__).resolve().parents[3]


# -- the record's table: results/tables/deviations.csv and the block of docs/deviations.md --------

DOC_BEGIN = "<!-- deviations:begin -->"
DOC_END = "<!-- deviations:end -->"
RUN_RECORD = "run.json"


def overlay_text(overlay: dict[str, Any], prefix: str = "") -> str:
    """A config overlay as `dotted.key: value` pairs joined by '; '."""
    parts = []
    for k, v in overlay.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and set(v) != {"mean", "sd"}:
            parts.append(overlay_text(v, key + "."))
        else:
            parts.append(f"{key}: {yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}")
    return "; ".join(parts)


def git_commit(repo: Path = REPO) -> str:
    """The checkout's commit (short hash), with `+src.<hash>` when the library (src/) has uncommitted
    changes: the code the pipeline ran is then not the commit's, and the hash tells such runs apart."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True).stdout

    commit = git("rev-parse", "--short", "HEAD").strip() or "unknown"
    diff = git("diff", "HEAD", "--", "src")
    return f"{commit}+src.{hashlib.sha1(diff.encode()).hexdigest()[:7]}" if diff else commit


def record_run(work: Path, commit: str, seeds: int) -> None:
    """Write the toggle folder's record: the commits its tables were built at (a rerun that built
    more, e.g. more seeds, adds its commit to the earlier ones) and its training seeds."""
    path = work / RUN_RECORD
    earlier = json.loads(path.read_text())["commit"].split(", ") if path.exists() else []
    commits = ", ".join(dict.fromkeys([*earlier, commit]))
    write_text_atomic(path, json.dumps({"commit": commits, "seeds": seeds}) + "\n")


def measured_at(work: Path) -> str:
    """The commit a toggle folder's tables were built at ("unrecorded" without its record)."""
    path = work / RUN_RECORD
    return json.loads(path.read_text())["commit"] if path.exists() else "unrecorded"


def metric_values(work: Path, metric: str) -> dict[str, np.ndarray]:
    """Per month, a toggle folder's values of `metric`: for `dqn_twr50` the DQN's mean TWR50 on
    the counted episodes per training seed (a share of time, 0-1); else the Tables 3-4 column of
    that name (one value). Empty when the folder's tables are not all built."""
    from hab.evaluation.stats import seed_means

    tables = work / "results" / "tables"
    if metric != "dqn_twr50":
        name = "forecast_score_zero" if metric.endswith("zero_pct") else "forecast_score_mean"
        path = tables / f"{name}.csv"
        if not path.exists():
            return {}
        frame = pd.read_csv(path).set_index("month")
        return {str(m): np.array([float(frame.loc[m, metric])]) for m in frame.index}
    if not (tables / "policies.csv").exists():
        return {}
    from hab.core.layout import Layout

    lay, out = Layout(work / "results"), {}
    for month_dir in sorted((work / "results" / "eval").glob("*/dqn")):
        files = lay.evaluation_seeds(month_dir.parent.name, "dqn").values()
        out[month_dir.parent.name] = seed_means([pd.read_csv(f) for f in files], "twr50", "counted")
    return out


def effect_interval(default: np.ndarray, toggled: np.ndarray, paired: bool,
                    level: float = 0.95) -> tuple[float, float, float]:
    """Toggled minus default (the metric's unit) with its t interval over training seeds: seed by
    seed when the toggle re-evaluates the default's own models (`paired`), else from the pooled
    seed-to-seed SD of both runs (`hab.evaluation.stats.two_sample_interval`). NaN bounds without a spread."""
    from hab.evaluation.stats import t_interval, two_sample_interval

    if paired and len(default) == len(toggled):
        return t_interval(toggled - default, level)
    return two_sample_interval(default, toggled, level)


def run_failure(work: Path) -> str:
    """The error a toggle folder's last Snakemake run stopped on ("" when it did not fail)."""
    log = work / "snakemake.log"
    if not log.exists():
        return ""
    lines = log.read_text().splitlines()
    if not any(line.startswith("Exiting because a job execution failed") for line in lines):
        return ""
    errors = [line.strip() for line in lines if re.match(r"\s*\w+Error: ", line) and "WorkflowError" not in line]
    return errors[0] if errors else "see its snakemake.log"


def element_row(e: Element, out_root: Path, months: Sequence[str]) -> dict[str, Any]:
    """One row of deviations.csv: the element's texts, its toggle and status, and per month the
    default's and the toggle's seed mean, the effect (toggled - default) and its seed interval."""
    row: dict[str, Any] = {"element": e.element, "paper": e.paper, "authors": e.authors, "hab_default": e.hab,
                           "why": e.why, "toggle": "", "toggle_name": e.toggle or "", "metric": "",
                           "status": f"not toggled: {e.not_toggled}", "measured_at": "",
                           "seeds_default": 0, "seeds_toggled": 0}
    nan = float("nan")
    row |= {f"{c}_{m}": nan for m in months for c in ("default", "toggled", "effect", "effect_lo", "effect_hi")}
    if e.toggle is None:
        return row
    t = TOGGLE_BY_NAME[e.toggle]
    row |= {"toggle": overlay_text(t.overlay), "metric": t.metric,
            "status": f"not measured yet{f' ({t.cost})' if t.cost else ''}: "
                      f"python -m hab.experiments.deviations --only {t.name}"}
    default = metric_values(out_root / "default", t.metric)
    toggled = metric_values(out_root / t.name, t.metric)
    common = [m for m in months if m in default and m in toggled]
    if not common:
        failure = run_failure(out_root / t.name)
        return row | ({"status": f"not measured: its run failed ({failure})"} if failure else {})
    row |= {"status": "measured", "seeds_default": len(default[common[0]]), "seeds_toggled": len(toggled[common[0]]),
            "measured_at": f"{measured_at(out_root / 'default')} / {measured_at(out_root / t.name)}"}
    for m in common:
        eff, lo, hi = effect_interval(default[m], toggled[m], paired=t.scope == "eval")
        row |= {f"default_{m}": float(default[m].mean()), f"toggled_{m}": float(toggled[m].mean()),
                f"effect_{m}": eff, f"effect_lo_{m}": lo, f"effect_hi_{m}": hi}
    return row


def element_table(out_root: Path, months: Sequence[str]) -> pd.DataFrame:
    """deviations.csv: one row per element of ELEMENTS, measured from the toggle folders under `out_root`."""
    return pd.DataFrame([element_row(e, out_root, months) for e in ELEMENTS])


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _effect_cell(row: pd.Series, month: str) -> str:
    eff, lo, hi = row[f"effect_{month}"], row[f"effect_lo_{month}"], row[f"effect_hi_{month}"]
    if pd.isna(eff):
        return "-"
    interval = "" if pd.isna(lo) else f" [{lo:+.3f}, {hi:+.3f}]"
    return f"{eff:+.3f}{interval} ({row[f'toggled_{month}']:.3f} vs {row[f'default_{month}']:.3f})"


def doc_block(table: pd.DataFrame, months: Sequence[str]) -> str:
    """The generated part of docs/deviations.md: every element, then the measured effects, from
    deviations.csv's rows (`table`), between the DOC_BEGIN and DOC_END markers."""
    head = ["| element | paper | authors' code (file @ commit) | hab default | why | toggle (the other value) |",
            "|---|---|---|---|---|---|"]
    rows = [f"| {_cell(r.element)} | {_cell(r.paper)} | {_cell(r.authors)} | {_cell(r.hab_default)} | {_cell(r.why)} | "
            f"{_cell('`' + r.toggle + '`' if r.toggle else r.status)} |" for r in table.itertuples()]
    effects = ["| element | metric | seeds (default / toggled) | measured at | " + " | ".join(months) + " |",
               "|---|---|---|---|" + "---|" * len(months)]
    for _, r in table[table["toggle_name"] != ""].iterrows():
        if r["status"] != "measured":
            effects.append(f"| {_cell(r['element'])} | {r['metric']} | - | {_cell(r['status'])} |" + " - |" * len(months))
            continue
        effects.append(f"| {_cell(r['element'])} | {r['metric']} | {r['seeds_default']} / {r['seeds_toggled']} | "
                       f"{r['measured_at']} | " + " | ".join(_effect_cell(r, m) for m in months) + " |")
    note = ("*Written by `python -m hab.experiments.deviations --table-only --doc docs/deviations.md` from "
            "`results/tables/deviations.csv`; do not edit by hand.*")
    return "\n".join([DOC_BEGIN, note, "", *head, *rows, "", "**Measured effects** (toggled minus hab's default; "
                      "[95 % seed interval]; (toggled vs default)):", "", *effects, DOC_END])


def splice_block(text: str, block: str, where: str) -> str:
    """`text` with its DOC_BEGIN ... DOC_END part (markers included) replaced by `block`."""
    if text.count(DOC_BEGIN) != 1 or text.count(DOC_END) != 1 or text.index(DOC_BEGIN) > text.index(DOC_END):
        raise ValueError(f"{where}: expected one '{DOC_BEGIN}' ... '{DOC_END}' block")
    head, rest = text.split(DOC_BEGIN)
    return head + block + rest.split(DOC_END, 1)[1]


TEXT_COLUMNS = ("element", "paper", "authors", "hab_default", "why", "toggle", "toggle_name", "metric", "status",
                "measured_at")


def read_record(path: Path) -> pd.DataFrame:
    """deviations.csv as written (empty texts as "", missing numbers as NaN)."""
    table = pd.read_csv(path, dtype={c: str for c in TEXT_COLUMNS})
    table[list(TEXT_COLUMNS)] = table[list(TEXT_COLUMNS)].fillna("")
    return table


def write_record(out_root: Path, months: Sequence[str], csv_path: Path, doc: Path | None) -> pd.DataFrame:
    """Write deviations.csv (atomically) and, with `doc`, the block of docs/deviations.md from it."""
    table = element_table(out_root, months)
    with atomic_path(csv_path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.4f")
    if doc is not None:
        written = read_record(csv_path)
        write_text_atomic(doc, splice_block(doc.read_text(), doc_block(written, months), str(doc)))
    return table


def _link(src: Path, dst: Path) -> None:
    if dst.is_symlink() or dst.exists():
        return
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.symlink_to(src.resolve(), target_is_directory=src.is_dir())


def prepare(toggle: Toggle, base: Path, work: Path, extra: dict[str, Any], models: Path | None = None) -> Path:
    """Lay out the toggle's folder: its overlay and links to what it reuses of the default run
    (`models`: the trained models an `eval` toggle reuses; default: the base run's)."""
    work.mkdir(parents=True, exist_ok=True)
    _link(base / "data", work / "data")
    if toggle.scope in ("score", "eval", "train"):
        _link(base / "results" / "winds", work / "results" / "winds")
    if toggle.scope == "eval":
        _link(models or base / "results" / "models", work / "results" / "models")
    overlay = _merge(extra, toggle.overlay)
    path = work / "overlay.yaml"
    with atomic_path(path) as tmp:
        tmp.write_text(yaml.safe_dump(overlay, sort_keys=False))
    return path


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def targets(toggle: Toggle) -> list[str]:
    """The tables the toggle rebuilds."""
    if toggle.scope == "score":
        return ["results/tables/forecast_score_zero.csv", "results/tables/forecast_score_mean.csv"]
    return ["results/tables/policies.csv", "results/tables/forecast_score_zero.csv",
            "results/tables/forecast_score_mean.csv"]


def run(toggle: Toggle, base: Path, out_root: Path, extra: dict[str, Any], cores: int,
        models: Path | None = None) -> Path:
    """Build the toggle's tables with Snakemake (nothing is rerun when they exist)."""
    work = out_root / toggle.name
    overlay = prepare(toggle, base, work, extra, models)
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(work),
           "--configfile", str(REPO / "config" / "config.yaml"), str(overlay), f"-c{cores}", *targets(toggle)]
    log = work / "snakemake.log"
    commit = git_commit()
    with open(log, "w") as fh:
        done = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, env=os.environ.copy())
    if done.returncode != 0:
        raise RuntimeError(f"toggle {toggle.name}: snakemake failed (rc {done.returncode}); see {log}")
    if "Nothing to be done" not in log.read_text():
        record_run(work, commit, int(yaml.safe_load(overlay.read_text())["train"]["seeds"]))
    return work


def default_toggle(base: Path, out_root: Path) -> tuple[Toggle, Path]:
    """The default run as a toggle of nothing, and the models the `eval` toggles reuse: the base
    run's when it has trained them, else the default is trained in its own folder and they are its."""
    if (base / "results" / "models").is_dir():
        return Toggle("default", {}, "eval"), base / "results" / "models"
    return Toggle("default", {}, "train"), out_root / "default" / "results" / "models"


def quick_scores(base_results: Path) -> pd.DataFrame:
    """Tables 3 and 4 of the default run's cubes under the score toggles (no pipeline run): per
    toggle and month, the zero shares and filtered means of both cubes, on the same windows."""
    import dataclasses

    from hab.core.layout import Layout
    from hab.score.tables import generator_for, mean_table, read_scores, score_month, zero_table
    from hab.winds.cube import open_cube

    cfg = load_config()
    lay = Layout(base_results)
    default = {m: read_scores(lay.root / "score" / f"{m}.csv") for m in cfg.months}
    lk_cfg = dataclasses.replace(cfg, score=dataclasses.replace(cfg.score, lookup_hours=(0.0, 6.0, 12.0, 18.0)))
    lookups = {}
    for m in cfg.months:
        syn, fc = lay.cubes(m)
        lookups[m] = score_month(open_cube(fc, kind="forecast").load(), open_cube(syn, kind="synthetic").load(),
                                 lk_cfg, generator_for(lk_cfg, m))
    rows = []
    for name, scores, filt in (("default", default, "each"), ("fs_lookups", lookups, "each"),
                               ("table4_filter", default, "forecast")):
        zero, mean = zero_table(scores).set_index("month"), mean_table(scores, filt).set_index("month")
        for m in cfg.months:
            rows.append({"toggle": name, "month": m, **zero.loc[m, ["forecast_zero_pct", "synthetic_zero_pct"]],
                         **mean.loc[m, ["forecast_mean", "synthetic_mean", "difference_mean"]]})
    return pd.DataFrame(rows)


def quick_eval(base_results: Path, policies: list[str]) -> pd.DataFrame:
    """Table 5 (counted and all episodes) of `policies` under each evaluation-only toggle, with the
    default run's cubes and first-seed models (no pipeline run, nothing retrained)."""
    from hab.core.config import deep_merge, from_dict
    from hab.core.layout import Layout
    from hab.evaluation.episodes import evaluate_policy
    from hab.winds.month import MonthData

    base = load_config()
    lay = Layout(base_results)
    toggles = [Toggle("default", {}, "eval"), *(t for t in TOGGLES if t.scope == "eval")]
    rows = []
    for m in base.months:
        for t in toggles:
            cfg = from_dict(deep_merge(base.to_dict(), t.overlay))
            data = MonthData.load(m, *lay.cubes(m), time_interpolation=cfg.winds.time_interpolation)
            for pol in policies:
                if t.name == "eval_epsilon" and pol != "dqn":
                    continue  # only the DQN explores
                df = evaluate_policy(pol, data, cfg, lay.model(m, 0) if pol == "dqn" else None)
                c = df[df["counted"]]
                rows.append({"toggle": t.name, "month": m, "policy": pol, "counted": len(c), "all": len(df),
                             "counted_twr50": c["twr50"].mean(), "all_twr50": df["twr50"].mean()})
                print(rows[-1], flush=True)
    return pd.DataFrame(rows)


def run_toggles(args: argparse.Namespace, base: Path, out_root: Path, p: argparse.ArgumentParser) -> None:
    """Run the default and the chosen toggles (`args.only`, default all), one folder each."""
    extra: dict[str, Any] = {"train": {"seeds": args.seeds}, "eval": {"policies": list(args.policies)}}
    chosen = [t for t in TOGGLES if args.only is None or t.name in args.only]
    unknown = set(args.only or ()) - set(TOGGLE_BY_NAME)
    if unknown:
        p.error(f"unknown toggle(s) {sorted(unknown)}; choose from {list(TOGGLE_BY_NAME)}")
    default, models = default_toggle(base, out_root)
    default_extra = _merge(extra, {"train": {"seeds": args.default_seeds or args.seeds}})
    for t in [default, *chosen]:
        print(f"[deviations] {t.name} ({t.scope})", flush=True)
        run(t, base, out_root, default_extra if t is default else extra, args.cores, models)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hab.experiments.deviations", description=__doc__.splitlines()[0])
    p.add_argument("--base", default=".", help="the default run's folder (holding data/ and results/)")
    p.add_argument("--only", nargs="*", default=None, help="toggle names to run (default: all)")
    p.add_argument("--seeds", type=int, default=1, help="training seeds of the retrained toggles (default 1)")
    p.add_argument("--policies", nargs="+", default=["dqn", "greedy", "oracle"],
                   help="policies to evaluate (default dqn greedy oracle; the DQN is always one)")
    p.add_argument("--default-seeds", type=int, default=None,
                   help="training seeds of the default when it is trained here (default: --seeds); its seed "
                        "spread is the noise the toggles' effects are read against")
    p.add_argument("--cores", type=int, default=2)
    p.add_argument("--out", default="results/tables/deviations.csv",
                   help="the record: one row per element of docs/deviations.md, with the measured effects")
    p.add_argument("--table-only", action="store_true",
                   help="run nothing: write --out (and --doc) from the toggle folders already built")
    p.add_argument("--doc", default=None, help="also write the generated block of this file (docs/deviations.md)")
    p.add_argument("--quick", action="store_true",
                   help="no pipeline runs: Tables 3-4 under the score toggles and Table 5 of --policies under the "
                        "evaluation-only toggles, from the default run's cubes and first-seed models")
    args = p.parse_args(argv)
    base = Path(args.base).resolve()
    if args.quick:
        for name, frame in (("score", quick_scores(base / "results")), ("eval", quick_eval(base / "results", args.policies))):
            path = Path(args.out).with_name(Path(args.out).stem + f"_{name}.csv")
            with atomic_path(path) as tmp:
                frame.to_csv(tmp, index=False, float_format="%.4f")
            print(frame.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
        return 0
    out_root = base / "results" / "deviations"
    if not args.table_only:
        run_toggles(args, base, out_root, p)
    months = load_config().months
    table = write_record(out_root, months, Path(args.out), Path(args.doc) if args.doc else None)
    print(table[["element", "status"]].to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
