"""The golden-results comparison (tests/golden.py): it finds a moved number, and the expected
tables it compares with are complete. The end-to-end run that feeds it is in test_workflow.py."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from golden import GOLDEN, TABLES, add_platform, assert_golden, compare_table, platform_fingerprint, read_meta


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


def test_the_expected_tables_are_committed_with_their_platforms() -> None:
    meta = json.loads((GOLDEN / "meta.json").read_text())
    assert meta["platforms"] and all(set(p) == set(platform_fingerprint()) for p in meta["platforms"])
    for table in TABLES:
        frame = pd.read_csv(GOLDEN / table)
        assert len(frame) > 0, table
    twr = pd.read_csv(GOLDEN / "twr50.csv")
    assert twr["month"].tolist() == ["2023-07"]


def _copy_golden(tmp_path: Path, platforms: list[dict]) -> tuple[Path, Path]:
    """A golden folder with the committed tables and `platforms`, and a run folder holding the same."""
    golden = tmp_path / "golden"
    run = tmp_path / "run" / "results" / "tables"
    golden.mkdir()
    run.mkdir(parents=True)
    for table in TABLES:
        shutil.copy(GOLDEN / table, golden / table)
        shutil.copy(GOLDEN / table, run / table)
    (golden / "meta.json").write_text(json.dumps({"written_at_commit": "x", "platforms": platforms}))
    return golden, tmp_path / "run"


def test_an_exact_match_adds_this_platform_and_makes_the_comparison_exact(tmp_path: Path) -> None:
    other = {k: "elsewhere" for k in platform_fingerprint()}
    golden, run = _copy_golden(tmp_path, [other])
    policies = run / "results" / "tables" / "policies.csv"
    frame = pd.read_csv(policies)
    learned = frame.index[frame["policy"] == "dqn"][0]
    col = "counted_twr50_mean"
    frame.loc[learned, col] += 0.01  # within the learned policy's tolerance
    frame.to_csv(policies, index=False)
    assert_golden(run, golden)  # another platform: compared within tolerances, passes
    assert add_platform(run, golden) != []  # not exact: this platform is not added
    assert read_meta(golden)["platforms"] == [other]
    shutil.copy(GOLDEN / "policies.csv", policies)
    assert add_platform(run, golden) == []
    assert read_meta(golden)["platforms"] == [other, platform_fingerprint()]
    add_platform(run, golden)  # listed once
    assert len(read_meta(golden)["platforms"]) == 2
    frame.to_csv(policies, index=False)
    with pytest.raises(AssertionError, match="compared exactly"):
        assert_golden(run, golden)  # now exact here: the same 0.01 fails
