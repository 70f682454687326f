"""The README's results block (hab.report.readme): written from a run's files between its markers."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from hab.report.readme import BEGIN, END, replace_block, results_block, score_markdown

REPO_README = __import__("pathlib").Path(__file__).resolve().parents[1] / "README.md"


def _run(tmp_path):  # noqa: ANN001, ANN202
    tables = tmp_path / "tables"
    tables.mkdir(parents=True)
    pd.DataFrame({"month": ["2023-07"], "samples": [500], "forecast_zero_pct": [1.25],
                  "synthetic_zero_pct": [0.0]}).to_csv(tables / "forecast_score_zero.csv", index=False)
    pd.DataFrame({"month": ["2023-07"], "forecast_mean": [0.78125], "synthetic_mean": [0.9]}).to_csv(
        tables / "forecast_score_mean.csv", index=False)
    (tmp_path / "summary.md").write_text("| month | dqn |\n|---|---|\n| 2023-07 | 0.991 [0.987, 0.996] |\n")
    bench = tmp_path / "benchmarks"
    (bench / "rules" / "train").mkdir(parents=True)
    (bench / "rules" / "train" / "seed0.tsv").write_text("s\tcpu_time\n95.5\t90.0\n")
    (bench / "demo.json").write_text(json.dumps({"wall_s": 700.0, "commit": "abc1234"}))
    return tmp_path


def test_the_block_quotes_the_run(tmp_path) -> None:  # noqa: ANN001
    block = results_block(_run(tmp_path), "fff0000", "2026-12-18")
    assert block.startswith(BEGIN) and block.endswith(END)
    assert "at commit `abc1234`" in block and "11 min 40 s after the install" in block
    assert "| training | 1 | 1.6 min | 96 s | 90 s |" in block
    # the paper's Table 3 and 4 values for July in brackets beside the measured ones
    assert "| 2023-07 | 500 | 1.2 % (8.56 %) | 0.0 % (0.18 %) | 0.781 (0.545) | 0.900 (0.736) |" in block
    assert "| 2023-07 | 0.991 [0.987, 0.996] |" in block


def test_replace_block_keeps_the_rest_and_needs_one_block() -> None:
    text = f"intro\n{BEGIN}\nold 0.123\n{END}\noutro\n"
    assert replace_block(text, f"{BEGIN}\nnew\n{END}") == f"intro\n{BEGIN}\nnew\n{END}\noutro\n"
    with pytest.raises(ValueError, match="README.md: expected one"):
        replace_block("no markers", "x")
    with pytest.raises(ValueError, match="expected one"):
        replace_block(text + text, "x")


def test_the_readme_has_one_results_block() -> None:
    text = REPO_README.read_text()
    assert text.count(BEGIN) == 1 and text.count(END) == 1


def test_score_table_without_paper_values() -> None:
    zero = pd.DataFrame({"month": ["2030-01"], "samples": [10], "forecast_zero_pct": [50.0], "synthetic_zero_pct": [25.0]})
    mean = pd.DataFrame({"month": ["2030-01"], "forecast_mean": [0.5], "synthetic_mean": [0.25]})
    assert "| 2030-01 | 10 | 50.0 % | 25.0 % | 0.500 | 0.250 |" in score_markdown(zero, mean, {})
