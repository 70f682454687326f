"""The README's results block (hab.report.readme): written from a run's files between its markers."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from hab.report.readme import (
    ARTEFACTS,
    BEGIN,
    END,
    MAP_BEGIN,
    MAP_END,
    artefact_block,
    artefact_markdown,
    replace_block,
    results_block,
    score_markdown,
)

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


def _tables(tmp_path):  # noqa: ANN001, ANN202
    root = _run(tmp_path)
    pd.DataFrame({"month": ["2023-01", "2023-07"], "counted_twr50_mean": [0.40625, 0.9904]}).to_csv(
        root / "tables" / "twr50.csv", index=False)
    return root


def test_the_artefact_map_quotes_todays_values_beside_the_papers(tmp_path) -> None:  # noqa: ANN001
    block = artefact_block(_tables(tmp_path), "fff0000", "2026-12-22")
    assert block.startswith(MAP_BEGIN) and block.endswith(MAP_END) and "at commit `abc1234`" in block
    lines = block.splitlines()
    # Table 5: the run's counted TWR50 per month, the paper's for the same months
    t5 = next(line for line in lines if line.startswith("| Table 5 |"))
    assert "`results/tables/twr50.csv`" in t5 and "| 0.406 / 0.990 | 0.20 / 0.51 |" in t5
    t3 = next(line for line in lines if line.startswith("| Table 3 |"))
    assert "| 1.2 | 8.56 |" in t3
    assert "| Table 6 (appendix) |" in block and "not built" not in t5
    assert all(f"| {a.paper} |" in block for a in ARTEFACTS)


def test_the_artefact_map_says_what_is_not_built(tmp_path) -> None:  # noqa: ANN001
    text = artefact_markdown(tmp_path, {})
    assert "| `results/tables/twr50.csv` | not built |" in text


def test_a_stale_value_cannot_survive_regeneration(tmp_path) -> None:  # noqa: ANN001
    root = _tables(tmp_path)
    text = f"top\n{MAP_BEGIN}\n| Table 5 | ... | 0.111 / 0.222 |\n{MAP_END}\nbottom\n"
    new = replace_block(text, artefact_block(root, "x", "2026-12-22"), "R.md", MAP_BEGIN, MAP_END)
    assert "0.111" not in new and "0.406 / 0.990" in new and new.startswith("top\n") and new.endswith("bottom\n")


def test_the_readme_has_one_artefact_block() -> None:
    text = REPO_README.read_text()
    assert text.count(MAP_BEGIN) == 1 and text.count(MAP_END) == 1
