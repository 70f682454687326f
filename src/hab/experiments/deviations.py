"""The record of departures from the paper: its elements, their toggles, and what each toggle measured.

The elements are package data, `hab/data/deviations.yaml` (validated by `deviations.schema.yaml`
beside it; `load_elements`): for every element of docs/deviations.md the paper's value (and where
in the paper), the authors' (and the file), hab's default and why, and the toggle that measures it
or why there is none. A toggle is a config overlay that switches hab's default to the paper's or
the authors' value. Each runs the pipeline in its own folder under `results/deviations/<name>/`
(`prepare`, `targets`; the command `hab deviations` runs them) with the same seeds, reusing from
the default run whatever the change does not touch:

- `score`: only the forecast-score samples and Tables 3-4 are rebuilt (cubes reused);
- `eval`: the cubes and the default's trained models are reused, the DQN is re-evaluated (the
  change acts on the environment or the evaluation, not on what the learner saw);
- `train`: the cubes are reused, the models retrained and re-evaluated;
- `winds`: everything from the soundings on is rebuilt.

A toggle folder's outcome is two files the runner writes: `run.json` (the commits its tables were
built at and its seeds, `record_run`) and `outcome.json` (the last run's exit status and error,
`record_outcome`). The record, `results/tables/deviations.csv` (`element_table`), has one row per
element; a measured one holds per month the default's and the toggle's mean over training seeds
(Table 5's DQN TWR50 on the counted episodes, or the Tables 3-4 column it changes), the effect
(toggled minus default) and its 95 % interval over the training seeds (`hab.evaluation.stats`),
and the commit each folder was built at. Its block of docs/deviations.md is rendered by
`hab.report.deviations`. `hab.experiments.quick_toggles` measures the score and evaluation
toggles without a pipeline run.
"""

from __future__ import annotations

import hashlib
import importlib.resources
import json
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from hab.core.config import deep_merge
from hab.core.io import atomic_path, write_text_atomic

RECORD = Path(str(importlib.resources.files("hab") / "data" / "deviations.yaml"))
RECORD_SCHEMA = RECORD.with_name("deviations.schema.yaml")
REPO = Path(__file__).resolve().parents[3]
RUN_RECORD = "run.json"
OUTCOME = "outcome.json"
SCOPES = ("score", "eval", "train", "winds")


@dataclass(frozen=True)
class Toggle:
    """One deviation: its name, the overlay that switches it to the authors' choice, and what it touches."""

    name: str
    overlay: dict[str, Any]
    scope: str  # score | eval | train | winds
    note: str = ""
    # the number its effect is read on: the DQN's Table 5 mean TWR50 (counted episodes), or a
    # Table 3-4 column of the forecast-score tables for a toggle that changes only those
    metric: str = "dqn_twr50"
    # why it has not been run where that is its cost (the record says so beside the command)
    cost: str = ""


@dataclass(frozen=True)
class Element:
    """One difference from the paper or the authors' code: what each says, hab's choice and why,
    and the toggle that measures it or why there is none."""

    element: str
    paper: str  # the paper's value and where in the paper it stands
    authors: str  # the authors' value and the file @ commit it was read in
    hab: str  # hab's default (config/config.yaml)
    why: str
    toggle: Toggle | None = None
    not_toggled: str = ""


def load_elements(path: Path = RECORD, schema: Path = RECORD_SCHEMA) -> tuple[Element, ...]:
    """The elements of the record file `path`, validated by `schema` (ValueError naming the file,
    the entry and the field); toggle names must be unique."""
    import jsonschema

    data = yaml.safe_load(path.read_text())
    errors = sorted(jsonschema.Draft202012Validator(yaml.safe_load(schema.read_text())).iter_errors(data),
                    key=lambda e: list(e.absolute_path))
    if errors:
        where = "/".join(str(p) for p in errors[0].absolute_path) or "(root)"
        raise ValueError(f"{path}: {where}: {errors[0].message}")
    out = []
    for entry in data["elements"]:
        toggle = entry.get("toggle")
        out.append(Element(**{**entry, "toggle": Toggle(**toggle) if toggle else None}))
    names = [e.toggle.name for e in out if e.toggle]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"{path}: toggle name(s) {twice} used by more than one element")
    return tuple(out)


ELEMENTS: tuple[Element, ...] = load_elements()
TOGGLES: tuple[Toggle, ...] = tuple(e.toggle for e in ELEMENTS if e.toggle)
TOGGLE_BY_NAME: dict[str, Toggle] = {t.name: t for t in TOGGLES}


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


# -- a toggle folder: its layout and the record of its runs ---------------------------------------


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


def record_outcome(work: Path, returncode: int, error: str = "") -> None:
    """Write the toggle folder's last run: its exit status and, when it failed, the error it stopped on."""
    write_text_atomic(work / OUTCOME, json.dumps({"returncode": int(returncode), "error": error}) + "\n")


def run_failure(work: Path) -> str:
    """The error a toggle folder's last run stopped on, from its `outcome.json` ("" when it did not fail
    or never ran)."""
    path = work / OUTCOME
    if not path.exists():
        return ""
    outcome = json.loads(path.read_text())
    if outcome["returncode"] == 0:
        return ""
    return outcome["error"] or f"exit status {outcome['returncode']}; see its snakemake.log"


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
    overlay = deep_merge(extra, toggle.overlay)
    path = work / "overlay.yaml"
    with atomic_path(path) as tmp:
        tmp.write_text(yaml.safe_dump(overlay, sort_keys=False))
    return path


def targets(toggle: Toggle) -> list[str]:
    """The tables the toggle rebuilds (paths relative to its folder)."""
    if toggle.scope == "score":
        return ["results/tables/forecast_score_zero.csv", "results/tables/forecast_score_mean.csv"]
    return ["results/tables/policies.csv", "results/tables/forecast_score_zero.csv",
            "results/tables/forecast_score_mean.csv"]


def default_toggle(base: Path, out_root: Path) -> tuple[Toggle, Path]:
    """The default run as a toggle of nothing, and the models the `eval` toggles reuse: the base
    run's when it has trained them, else the default is trained in its own folder and they are its."""
    if (base / "results" / "models").is_dir():
        return Toggle("default", {}, "eval"), base / "results" / "models"
    return Toggle("default", {}, "train"), out_root / "default" / "results" / "models"


# -- the record's table: results/tables/deviations.csv -------------------------------------------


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


TEXT_COLUMNS = ("element", "paper", "authors", "hab_default", "why", "toggle", "toggle_name", "metric", "status",
                "measured_at")
# the per-month numbers of a row, (metric, statistic) in the order of their columns
MONTH_STATISTICS = (("default", "value"), ("toggled", "value"), ("effect", "value"), ("effect", "lo"), ("effect", "hi"))


def element_long(e: Element, out_root: Path, months: Sequence[str]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """One element of deviations.csv: its texts, toggle and status, seed counts (a mapping), and the
    long rows (element, month, metric, statistic, value) of the default's and the toggle's seed
    means, the effect (toggled - default) and its seed interval."""
    from hab.evaluation.stats import cells, interval_cells

    t = e.toggle
    row: dict[str, Any] = {"element": e.element, "paper": e.paper, "authors": e.authors, "hab_default": e.hab,
                           "why": e.why, "toggle": "", "toggle_name": t.name if t else "", "metric": "",
                           "status": f"not toggled: {e.not_toggled}", "measured_at": "",
                           "seeds_default": 0, "seeds_toggled": 0}
    nan = float("nan")
    values = {m: {"default": nan, "toggled": nan, "effect": (nan, nan, nan)} for m in months}
    if t is not None:
        row |= {"toggle": overlay_text(t.overlay), "metric": t.metric,
                "status": f"not measured yet{f' ({t.cost})' if t.cost else ''}: hab deviations --only {t.name}"}
        default = metric_values(out_root / "default", t.metric)
        toggled = metric_values(out_root / t.name, t.metric)
        common = [m for m in months if m in default and m in toggled]
        if not common:
            failure = run_failure(out_root / t.name)
            if failure:
                row["status"] = f"not measured: its run failed ({failure})"
        else:
            row |= {"status": "measured", "seeds_default": len(default[common[0]]),
                    "seeds_toggled": len(toggled[common[0]]),
                    "measured_at": f"{measured_at(out_root / 'default')} / {measured_at(out_root / t.name)}"}
            for m in common:
                values[m] = {"default": float(default[m].mean()), "toggled": float(toggled[m].mean()),
                             "effect": effect_interval(default[m], toggled[m], paired=t.scope == "eval")}
    long = []
    for m, v in values.items():
        key = {"element": e.element, "month": m}
        long += cells(key, "", "default", value=v["default"]) + cells(key, "", "toggled", value=v["toggled"])
        eff, lo, hi = v["effect"]
        long += [{**c, "statistic": c["statistic"].removeprefix("ci_")}
                 for c in interval_cells(key, "", "effect", {"mean": eff, "ci_lo": lo, "ci_hi": hi})]
    return row, long


def element_table(out_root: Path, months: Sequence[str]) -> pd.DataFrame:
    """deviations.csv: one row per element, measured from the toggle folders under `out_root`; the
    per-month numbers widened from the long rows as `<statistic>_<month>` (`stats.column_name`)."""
    from hab.evaluation.stats import column_name, long_frame, widen

    texts, long = [], []
    for e in ELEMENTS:
        row, rows = element_long(e, out_root, months)
        texts.append(row)
        long += rows
    numbers = widen(long_frame(long, ["element", "month"]), ["element"], suffix="month")
    # the old column order: every month's default, toggled, effect, effect_lo, effect_hi
    order = [column_name("", metric, statistic, m) for m in months for metric, statistic in MONTH_STATISTICS]
    return pd.concat([pd.DataFrame(texts), numbers[order]], axis=1)


def read_record(path: Path) -> pd.DataFrame:
    """deviations.csv as written (empty texts as "", missing numbers as NaN)."""
    table = pd.read_csv(path, dtype={c: str for c in TEXT_COLUMNS})
    table[list(TEXT_COLUMNS)] = table[list(TEXT_COLUMNS)].fillna("")
    return table


def write_record(out_root: Path, months: Sequence[str], csv_path: Path, doc: Path | None) -> pd.DataFrame:
    """Write deviations.csv (atomically) and, with `doc`, the block of docs/deviations.md from it."""
    from hab.report.deviations import doc_block, splice_block

    table = element_table(out_root, months)
    with atomic_path(csv_path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.4f")
    if doc is not None:
        written = read_record(csv_path)
        write_text_atomic(doc, splice_block(doc.read_text(), doc_block(written, months), str(doc)))
    return table
