"""The golden-results comparison (tests/golden.py): it finds a moved number, and the expected
tables it compares with are complete. The end-to-end run that feeds it is in test_workflow.py."""

from __future__ import annotations

import json

import pandas as pd
from golden import GOLDEN, TABLES, compare_table, platform_fingerprint


def _policies() -> pd.DataFrame:
    return pd.DataFrame({"month": ["2023-07"] * 3, "policy": ["dqn", "greedy", "stay"],
                         "twr50_mean": [0.5, 0.4, 0.1], "n": [32, 32, 32]})


def test_equal_tables_compare_clean_exactly_and_within_tolerance() -> None:
    assert compare_table("policies.csv", _policies(), _policies(), exact=True) == []
    assert compare_table("policies.csv", _policies(), _policies(), exact=False) == []


def test_the_last_bit_of_a_value_fails_the_exact_comparison() -> None:
    got = _policies()
    got.loc[1, "twr50_mean"] = 0.4 + 1e-15
    (line,) = compare_table("policies.csv", got, _policies(), exact=True)
    assert "row 1 twr50_mean" in line and "0.4" in line


def test_tolerances_are_tighter_for_baselines_than_for_the_learned_policy() -> None:
    got = _policies()
    got.loc[0, "twr50_mean"] += 0.1  # the DQN: within its 0.15
    assert compare_table("policies.csv", got, _policies(), exact=False) == []
    got.loc[1, "twr50_mean"] += 0.05  # greedy: beyond the baselines' 0.02
    (line,) = compare_table("policies.csv", got, _policies(), exact=False)
    assert "row 1" in line and "tolerance 0.02" in line


def test_a_changed_shape_or_label_is_reported() -> None:
    assert "columns" in compare_table("policies.csv", _policies().drop(columns="n"), _policies(), exact=True)[0]
    assert "rows" in compare_table("policies.csv", _policies().iloc[:2], _policies(), exact=True)[0]
    got = _policies()
    got.loc[2, "policy"] = "random"
    assert "row 2 policy" in compare_table("policies.csv", got, _policies(), exact=False)[0]


def test_the_expected_tables_are_committed_with_their_platform() -> None:
    meta = json.loads((GOLDEN / "meta.json").read_text())
    assert set(meta["platform"]) == set(platform_fingerprint())
    for table in TABLES:
        frame = pd.read_csv(GOLDEN / table)
        assert len(frame) > 0, table
    twr = pd.read_csv(GOLDEN / "twr50.csv")
    assert twr["month"].tolist() == ["2023-07"]

