"""The README's generated blocks, written from a demo run's files, never by hand.

`make readme-results` (after `make demo`) replaces what stands between the README's markers

    <!-- artefacts:begin -->        <!-- results:begin -->
    <!-- artefacts:end -->          <!-- results:end -->

with `artefact_block`, the paper-artefact map (each table and figure of the paper, its target, its
file, and today's value beside the paper's: `ARTEFACTS`), and `results_block`: the commit and date
it was made at, the demo's wall time (`results/benchmarks/demo.json`, written by `make demo`) and
per-stage job times (the rules' benchmark files, `hab.report.timings`), the forecast-score tables
beside the paper's Tables 3-4, and Table 5 (`results/summary.md`, the `summary` rule's). A change
that moves any of these regenerates the blocks in the same commit.

    python -m hab.report.readme [--results results] [--readme README.md]
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import yaml

from hab.core.io import write_text_atomic
from hab.report.html import PAPER_VALUES
from hab.report.timings import demo_record_path, format_minutes, recorded_stage_times, stage_markdown

BEGIN = "<!-- results:begin -->"
END = "<!-- results:end -->"
MAP_BEGIN = "<!-- artefacts:begin -->"
MAP_END = "<!-- artefacts:end -->"


@dataclass(frozen=True)
class Artefact:
    """One table or figure of the paper: what it is, the Snakemake target and file that make it,
    and, for a table, the column of that file (per month) quoted as today's value."""

    paper: str
    what: str
    target: str
    file: str
    column: str | None = None  # a per-month column of `file` (a CSV under results/tables/)
    paper_key: tuple = ()  # where the paper's per-month value sits in paper_values.yaml: (table, *keys)
    percent: bool = False


ARTEFACTS: tuple[Artefact, ...] = (
    Artefact("Table 3", "forecast scores of zero, ERA5 forecast (%)", "results/tables/forecast_score_zero.csv",
             "results/tables/forecast_score_zero.csv", "forecast_zero_pct", (3, "forecast_zero_pct"), True),
    Artefact("Table 4", "mean forecast score > 0, ERA5 forecast", "results/tables/forecast_score_mean.csv",
             "results/tables/forecast_score_mean.csv", "forecast_mean", (4, "forecast", "mean")),
    Artefact("Table 5", "mean TWR50 of the DQN, counted episodes", "results/tables/twr50.csv",
             "results/tables/twr50.csv", "counted_twr50_mean", (5, "twr50", "mean")),
    Artefact("Table 6 (appendix)", "ERA5 vs synthetic model variation per level", "results/tables/model_variation.csv",
             "results/tables/model_variation.csv"),
    Artefact("Figure 1", "a flown episode: altitude profile and track", "evaluation",
             "results/figures/simulator_snapshot.png"),
    Artefact("Figure 2", "learning curves", "learning_curves", "results/figures/learning_curve_{month}.png"),
    Artefact("Figure 3", "radiosonde sites and synthetic winds at one level", "winds",
             "results/figures/winds_50hPa_{month}.png"),
    Artefact("Figure 4", "ERA5 vs synthetic model variation", "winds", "results/figures/model_variation.png"),
    Artefact("Figure 5", "forecast-score distributions", "results/figures/forecast_score_distribution.png",
             "results/figures/forecast_score_distribution.png"),
    Artefact("Figure 6", "forecast score vs TWR50 heatmaps", "evaluation",
             "results/figures/twr50_vs_forecast_score.png"),
    Artefact("Figure 7", "station-keeping trajectories", "evaluation", "results/figures/trajectories.png"),
)


def _paper_value(paper: dict, key: tuple, month: str) -> float | None:
    node = paper.get(key[0], {}).get("values", {}).get(month) if key else None
    for k in key[1:]:
        node = node.get(k) if isinstance(node, dict) else None
    return node if isinstance(node, (int, float)) else None


def artefact_markdown(results_dir: str | Path, paper: dict) -> str:
    """The paper-artefact map as a markdown table: per table its months' values from the run under
    `results_dir` (`/`-separated, in month order) beside the paper's; "not built" when absent."""
    root = Path(results_dir)
    lines = ["| paper | what | target | file | today (offline demo) | paper (real SW USA data) |",
             "|---|---|---|---|---|---|"]
    for a in ARTEFACTS:
        today, ref = "", ""
        if a.column is not None:
            path = root / Path(a.file).relative_to("results")
            if path.is_file():
                frame = pd.read_csv(path).set_index("month")
                fmt = (lambda v: f"{v:.1f}") if a.percent else (lambda v: f"{v:.3f}")
                today = " / ".join(fmt(frame.loc[m, a.column]) for m in frame.index)
                refs = [_paper_value(paper, a.paper_key, m) for m in frame.index]
                ref = " / ".join("-" if r is None else (f"{r:g}" if a.percent or round(r, 2) != r else f"{r:.2f}")
                                 for r in refs)
            else:
                today = "not built"
        else:
            today = "see the file" if a.paper.startswith("Table") else "figure"
        target = "the file" if a.target == a.file else f"`{a.target}`"
        lines.append(f"| {a.paper} | {a.what} | {target} | `{a.file}` | {today} | {ref} |")
    return "\n".join(lines)


def artefact_block(results_dir: str | Path, commit: str, date: str) -> str:
    """The README's paper-artefact map from the run under `results_dir` (markers included)."""
    root = Path(results_dir)
    paper = yaml.safe_load(Path(PAPER_VALUES).read_text())["tables"]
    record = demo_record_path(root)
    made_at = (json.loads(record.read_text()).get("commit") if record.is_file() else None) or commit
    return "\n".join([MAP_BEGIN, f"*Written by `make readme-results` on {date} from the run at commit `{made_at}`; "
                      "values per month, 2023-01 / 2023-04 / 2023-07 / 2023-10.*", "",
                      artefact_markdown(root, paper), MAP_END])


def score_markdown(zero: pd.DataFrame, mean: pd.DataFrame, paper: dict) -> str:
    """Forecast-score zeros (%) and means of the scores above 0 per month and cube, the paper's
    value (Tables 3 and 4, real SW USA data) in brackets where it has the month."""
    z = zero.set_index("month")
    m = mean.set_index("month")
    p3 = paper.get(3, {}).get("values", {})
    p4 = paper.get(4, {}).get("values", {})

    def cell(value: float, ref: float | None, pct: bool) -> str:
        text = f"{value:.1f} %" if pct else f"{value:.3f}"
        if ref is None:
            return text
        return text + (f" ({ref:g} %)" if pct else f" ({ref:g})")

    lines = ["| month | samples | zero, forecast cube | zero, synthetic cube | mean score > 0, forecast | "
             "mean score > 0, synthetic |", "|---|---|---|---|---|---|"]
    for month in z.index:
        a, b = p3.get(month, {}), p4.get(month, {})
        lines.append(
            f"| {month} | {int(z.loc[month, 'samples']):,} "
            f"| {cell(z.loc[month, 'forecast_zero_pct'], a.get('forecast_zero_pct'), True)} "
            f"| {cell(z.loc[month, 'synthetic_zero_pct'], a.get('synthetic_zero_pct'), True)} "
            f"| {cell(m.loc[month, 'forecast_mean'], b.get('forecast', {}).get('mean'), False)} "
            f"| {cell(m.loc[month, 'synthetic_mean'], b.get('synthetic', {}).get('mean'), False)} |")
    return "\n".join(lines)


def results_block(results_dir: str | Path, commit: str, date: str) -> str:
    """The README's results block from the run under `results_dir` (markers included)."""
    root = Path(results_dir)
    paper = yaml.safe_load(Path(PAPER_VALUES).read_text())["tables"]
    record = demo_record_path(root)
    demo = json.loads(record.read_text()) if record.is_file() else {}
    made_at = demo.get("commit") or commit
    parts = [BEGIN, f"*Written by `make readme-results` on {date} from a `make demo` run at commit `{made_at}`; "
             "do not edit by hand.*", ""]
    if demo:
        parts += [f"`make demo` took {format_minutes(demo['wall_s'])} after the install. Job time per stage "
                  "(two jobs at a time on 2 cores):", ""]
    else:
        parts += ["Job time per stage (no `make demo` wall time recorded):", ""]
    parts += [stage_markdown(recorded_stage_times(demo, root)), "",
              "Forecast score per month (the paper's Tables 3 and 4 in brackets, real SW USA data):", "",
              score_markdown(pd.read_csv(root / "tables" / "forecast_score_zero.csv"),
                             pd.read_csv(root / "tables" / "forecast_score_mean.csv"), paper), "",
              "Station keeping, the paper's Table 5 protocol (`results/summary.md`):", "",
              (root / "summary.md").read_text().strip(), END]
    return "\n".join(parts)


def replace_block(text: str, block: str, where: str = "README.md", begin: str = BEGIN, end: str = END) -> str:
    """`text` with the part between `begin` and `end` (markers included) replaced by `block`."""
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        raise ValueError(f"{where}: expected one '{begin}' ... '{end}' block")
    head, rest = text.split(begin)
    return head + block + rest.split(end, 1)[1]


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m hab.report.readme`."""
    ap = argparse.ArgumentParser(description="rewrite the README's generated blocks from a demo run")
    ap.add_argument("--results", default="results")
    ap.add_argument("--readme", default="README.md")
    args = ap.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    readme = Path(args.readme)
    text = replace_block(readme.read_text(), results_block(args.results, commit or "unknown", date), str(readme))
    text = replace_block(text, artefact_block(args.results, commit or "unknown", date), str(readme),
                         MAP_BEGIN, MAP_END)
    write_text_atomic(readme, text)
    print(f"{readme}: results and artefact blocks rewritten from {args.results} (commit {commit})")


if __name__ == "__main__":
    main()
