"""The README's results block, written from a demo run's files, never by hand.

`make readme-results` (after `make demo`) replaces what stands between the README's markers

    <!-- results:begin -->
    <!-- results:end -->

with `results_block`: the commit and date it was made at, the demo's wall time
(`results/benchmarks/demo.json`, written by `make demo`) and per-stage job times (the rules'
benchmark files, `hab.report.timings`), the forecast-score tables beside the paper's Tables 3-4,
and Table 5 (`results/summary.md`, the `summary` rule's). A change that moves any of these
regenerates the block in the same commit.

    python -m hab.report.readme [--results results] [--readme README.md]
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
from pathlib import Path

import pandas as pd
import yaml

from hab.core.io import write_text_atomic
from hab.report.html import PAPER_VALUES
from hab.report.timings import demo_record_path, format_minutes, stage_markdown, stage_times

BEGIN = "<!-- results:begin -->"
END = "<!-- results:end -->"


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
    parts += [stage_markdown(stage_times(root)), "",
              "Forecast score per month (the paper's Tables 3 and 4 in brackets, real SW USA data):", "",
              score_markdown(pd.read_csv(root / "tables" / "forecast_score_zero.csv"),
                             pd.read_csv(root / "tables" / "forecast_score_mean.csv"), paper), "",
              "Station keeping, the paper's Table 5 protocol (`results/summary.md`):", "",
              (root / "summary.md").read_text().strip(), END]
    return "\n".join(parts)


def replace_block(text: str, block: str, where: str = "README.md") -> str:
    """`text` with the part between BEGIN and END (markers included) replaced by `block`."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"{where}: expected one '{BEGIN}' ... '{END}' block")
    head, rest = text.split(BEGIN)
    return head + block + rest.split(END, 1)[1]


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m hab.report.readme`."""
    ap = argparse.ArgumentParser(description="rewrite the README's results block from a demo run")
    ap.add_argument("--results", default="results")
    ap.add_argument("--readme", default="README.md")
    args = ap.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    readme = Path(args.readme)
    block = results_block(args.results, commit or "unknown", date)
    write_text_atomic(readme, replace_block(readme.read_text(), block, str(readme)))
    print(f"{readme}: results block rewritten from {args.results} (commit {commit})")


if __name__ == "__main__":
    main()
