"""The report's HTML tables: column groups, the month x policy pivot, the paper's values beside."""

from __future__ import annotations

import base64
import re

import pandas as pd
import pytest

from hab.report.html import column_groups, format_cell, read_paper_values, render_table, table_html


def _cells(html_text: str) -> list[list[str]]:
    rows = re.findall(r"<tr>(.*?)</tr>", html_text)
    return [re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", r) for r in rows]


def test_groups_join_mean_sd_ci_and_n() -> None:
    groups = column_groups(["month", "counted_twr50_mean", "counted_twr50_sd", "counted_twr50_ci_lo",
                            "counted_twr50_ci_hi", "forecast_n", "forecast_mean", "ci_method", "lonely_sd"],
                           skip=["month"])
    assert [(g.name, sorted(g.parts)) for g in groups] == [
        ("counted_twr50", ["ci_hi", "ci_lo", "mean", "sd"]), ("forecast", ["mean", "n"]),
        ("ci_method", ["value"]), ("lonely_sd", ["value"])]
    row = {"counted_twr50_mean": 0.4321, "counted_twr50_sd": 0.25, "counted_twr50_ci_lo": 0.40,
           "counted_twr50_ci_hi": float("nan")}
    assert format_cell(row, groups[0]) == "0.432 ± 0.250 [0.400, –]"
    assert format_cell({"forecast_n": 500, "forecast_mean": 0.7868}, groups[1]) == "0.787 (n = 500)"
    (diff,) = column_groups(["dqn_minus_greedy", "dqn_minus_greedy_ci_lo", "dqn_minus_greedy_ci_hi"])
    assert format_cell({"dqn_minus_greedy": 0.05, "dqn_minus_greedy_ci_lo": 0.01, "dqn_minus_greedy_ci_hi": 0.09},
                       diff) == "0.050 [0.010, 0.090]"


def test_paper_values_are_the_papers_tables() -> None:
    paper = read_paper_values()
    assert {t.number for t in paper.values()} == {3, 4, 5}
    assert paper["forecast_score_zero"].values["2023-10"]["forecast_zero_pct"] == 73.4
    assert paper["forecast_score_mean"].values["2023-04"]["difference"] == {"mean": 0.299, "sd": 0.19}
    assert paper["twr50"].values["2023-07"]["twr50"] == {"mean": 0.51, "sd": 0.31}


def test_twr50_gets_the_paper_beside_the_counted_episodes(tmp_path) -> None:  # noqa: ANN001
    df = pd.DataFrame({"month": ["2023-01", "2023-07"], "seeds": [2, 2],
                       "counted_episodes": [300, 512], "counted_twr50_mean": [0.2, 0.8], "counted_twr50_sd": [0.1, 0.2],
                       "all_twr50_mean": [0.1, 0.8], "all_twr50_sd": [0.1, 0.2], "ci_method": ["seeds", "seeds"]})
    csv = tmp_path / "twr50.csv"
    df.to_csv(csv, index=False)
    out = tmp_path / "twr50.html"
    render_table(csv, out, "Table 5")
    text = out.read_text()
    head, jan, jul = _cells(text)
    assert head[:5] == ["month", "seeds", "counted_episodes", "counted_twr50", "paper (Table 5)"]
    assert jan[3:5] == ["0.200 ± 0.100", "0.2 ± 0.25"] and jul[4] == "0.51 ± 0.31"
    assert "paper" not in head[5]  # the paper's numbers are for the counted episodes only
    link = re.search(r'href="data:text/csv;base64,([^"]+)"', text).group(1)
    assert base64.b64decode(link).decode() == csv.read_text()  # the CSV travels inside, unchanged


def test_policies_pivot_month_by_policy() -> None:
    df = pd.DataFrame({"month": ["2023-01", "2023-01", "2023-07", "2023-07"], "policy": ["dqn", "greedy"] * 2,
                       "twr50_mean": [0.1, 0.2, 0.3, 0.4], "twr50_sd": [0.01, 0.02, 0.03, 0.04],
                       "total_reward_mean": [1000.0, 2000.0, 3000.0, 4000.0]})
    text = table_html(df, "policies", "Policies")
    tables = text.split("<h3>")[1:]
    assert [t.split("</h3>")[0] for t in tables] == ["twr50", "total_reward"]
    head, jan, jul = _cells(tables[0])
    assert head == ["month", "dqn", "greedy"]
    assert jan == ["2023-01", "0.100 ± 0.010", "0.200 ± 0.020"] and jul[2] == "0.400 ± 0.040"
    assert _cells(tables[1])[2] == ["2023-07", "3,000", "4,000"]


def test_missing_pairs_and_unreadable_input_are_clear(tmp_path) -> None:  # noqa: ANN001
    df = pd.DataFrame({"month": ["2023-01", "2023-01"], "policy": ["dqn", "stay"], "x": [1.5, 2.5]})
    only_dqn = table_html(df.iloc[:1].assign(month=["2023-01"]).pipe(lambda d: pd.concat(
        [d, pd.DataFrame({"month": ["2023-04"], "policy": ["stay"], "x": [3.5]})])), "p", "P")
    assert _cells(only_dqn)[1] == ["2023-01", "1.500", "–"]
    bad = tmp_path / "values.yaml"
    bad.write_text("tables: {5: {title: t, csv: twr50, beside: {twr50: [twr50]}, values: {2023-01: {fs: 1}}}}\n")
    with pytest.raises(ValueError, match=r"values.yaml: tables.5.values.2023-01: key\(s\) \['fs'\]"):
        read_paper_values(bad)
    with pytest.raises(ValueError, match="missing.csv: cannot be read"):
        render_table(tmp_path / "missing.csv", tmp_path / "x.html", "x")


def test_wide_short_table_is_turned_with_the_paper_row_under_its_group() -> None:
    cols = {"month": ["2023-01", "2023-04"], "seeds": [3, 3]}
    for which in ("counted", "all"):
        cols |= {f"{which}_episodes": [400, 512], f"{which}_twr50_mean": [0.2, 0.3], f"{which}_twr50_sd": [0.1, 0.1],
                 f"{which}_twr50_ci_lo": [0.15, 0.25], f"{which}_twr50_ci_hi": [0.25, 0.35],
                 f"{which}_fs_mean": [0.4, 0.5], f"{which}_fs_sd": [0.2, 0.2]}
    cols["ci_method"] = ["t over seed means"] * 2
    text = table_html(pd.DataFrame(cols), "twr50", "Table 5", paper=read_paper_values()["twr50"])
    rows = _cells(text)
    assert rows[0] == ["month", "2023-01", "2023-04"]
    names = [r[0] for r in rows[1:]]
    assert names[:5] == ["seeds", "counted_episodes", "counted_twr50", "paper (Table 5)", "counted_fs"]
    assert rows[3][1:] == ["0.200 ± 0.100 [0.150, 0.250]", "0.300 ± 0.100 [0.250, 0.350]"]
    assert rows[4][1:] == ["0.2 ± 0.25", "0.39 ± 0.31"] and rows[6][1:] == ["0.38 ± 0.21", "0.33 ± 0.2"]
    assert names.count("paper (Table 5)") == 2 and names[-1] == "ci_method"
