"""The score and evaluation toggles of the deviations record measured without a pipeline run.

`quick_scores` rebuilds Tables 3-4 of the base run's cubes under each toggle that changes the score
settings; `quick_eval` flies Table 5's episodes with the base run's cubes and first-seed models
under each evaluation-only toggle. Both take the base run's config (its months, windows and
settings; `hab deviations --quick --config ...`), never the packaged defaults.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from hab.core.config import Config
from hab.experiments.deviations import TOGGLES, Toggle


def _toggled(cfg: Config, toggle: Toggle) -> Config:
    return cfg.with_(toggle.overlay)


def quick_scores(base_results: Path, cfg: Config) -> pd.DataFrame:
    """Tables 3 and 4 of the base run's cubes under the score toggles (no pipeline run): per toggle
    and month, the zero shares and filtered means of both cubes, on the same windows. `cfg` is the
    base run's config (its months, windows and score settings)."""
    from hab.core.layout import Layout
    from hab.score.tables import generator_for, mean_table, read_scores, score_month, zero_table
    from hab.winds.cube import open_cube

    lay = Layout(base_results)
    default = {m: read_scores(lay.root / "score" / f"{m}.csv") for m in cfg.months}
    rows = []
    for t in (Toggle("default", {}, "score"), *(t for t in TOGGLES if "score" in t.overlay)):
        t_cfg = _toggled(cfg, t)
        scores = default
        if t_cfg.score.with_("table_filter", cfg.score.table_filter) != cfg.score:
            scores = {}
            for m in cfg.months:
                syn, fc = lay.cubes(m)
                scores[m] = score_month(open_cube(fc, kind="forecast").load(), open_cube(syn, kind="synthetic").load(),
                                        t_cfg, generator_for(t_cfg, m))
        zero = zero_table(scores).set_index("month")
        mean = mean_table(scores, t_cfg.score.table_filter).set_index("month")
        for m in cfg.months:
            rows.append({"toggle": t.name, "month": m, **zero.loc[m, ["forecast_zero_pct", "synthetic_zero_pct"]],
                         **mean.loc[m, ["forecast_mean", "synthetic_mean", "difference_mean"]]})
    return pd.DataFrame(rows)


def quick_eval(base_results: Path, cfg: Config, policies: Sequence[str]) -> pd.DataFrame:
    """Table 5 (counted and all episodes) of `policies` under each evaluation-only toggle, with the
    base run's cubes and first-seed models under its config `cfg` (no pipeline run, nothing retrained)."""
    from hab.core.layout import Layout
    from hab.evaluation.episodes import evaluate_policy
    from hab.winds.month import MonthData

    lay = Layout(base_results)
    toggles = [Toggle("default", {}, "eval"), *(t for t in TOGGLES if t.scope == "eval")]
    rows = []
    for m in cfg.months:
        for t in toggles:
            t_cfg = _toggled(cfg, t)
            data = MonthData.load(m, *lay.cubes(m), time_interpolation=t_cfg.winds.time_interpolation)
            for pol in policies:
                if t.name == "eval_epsilon" and pol != "dqn":
                    continue  # only the DQN explores
                df = evaluate_policy(pol, data, t_cfg, lay.model(m, 0) if pol == "dqn" else None)
                c = df[df["counted"]]
                rows.append({"toggle": t.name, "month": m, "policy": pol, "counted": len(c), "all": len(df),
                             "counted_twr50": c["twr50"].mean(), "all_twr50": df["twr50"].mean()})
                print(rows[-1], flush=True)
    return pd.DataFrame(rows)
