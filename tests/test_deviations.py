"""The deviation toggles (each a valid config change of one element, laid out with what it reuses), the
record file they are read from, the record they measure (deviations.csv and the block of
docs/deviations.md written from it, `hab.report.deviations`), and the `hab deviations` runner, which
decides by exit status and output files."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from hab.core.config import load_config
from hab.experiments.deviations import (
    ELEMENTS,
    TOGGLE_BY_NAME,
    TOGGLES,
    Toggle,
    effect_interval,
    load_elements,
    measured_at,
    prepare,
    read_record,
    record_outcome,
    record_run,
    run_failure,
    write_record,
)
from hab.report.deviations import DOC_BEGIN, DOC_END, doc_block, splice_block


def test_every_toggle_is_a_valid_config_that_changes_something():
    base = load_config()
    names = [t.name for t in TOGGLES]
    assert len(set(names)) == len(names)
    for t in TOGGLES:
        assert t.scope in ("score", "eval", "train", "winds"), t.name
        assert base.with_(t.overlay, validate=True) != base, f"toggle {t.name} changes nothing"


def test_prepare_links_what_the_scope_reuses(tmp_path):
    base = tmp_path / "base"
    for d in ("data", "results/winds", "results/models"):
        (base / d).mkdir(parents=True)
    extra = {"train": {"seeds": 1}, "eval": {"policies": ["dqn", "greedy"]}}
    ev = prepare(Toggle("e", {"sim": {"stay_ms": {"mean": 0.0, "sd": 0.0}}}, "eval"), base, tmp_path / "e", extra)
    assert (tmp_path / "e/results/models").is_symlink() and (tmp_path / "e/results/winds").is_symlink()
    assert yaml.safe_load(ev.read_text()) == {"train": {"seeds": 1}, "eval": {"policies": ["dqn", "greedy"]},
                                              "sim": {"stay_ms": {"mean": 0.0, "sd": 0.0}}}
    prepare(Toggle("t", {"train": {"dqn": {"gamma": 0.95}}}, "train"), base, tmp_path / "t", extra)
    assert (tmp_path / "t/results/winds").is_symlink() and not (tmp_path / "t/results/models").exists()
    prepare(Toggle("w", {"winds": {"smoothing_sigma_cells": 12}}, "winds"), base, tmp_path / "w", extra)
    assert not (tmp_path / "w/results/winds").exists() and (tmp_path / "w/data").is_symlink()


# -- the record: deviations.csv and the generated block of docs/deviations.md --------------------

DOC = Path(__file__).resolve().parents[1] / "docs" / "deviations.md"
RESULTS_CSV = Path(__file__).resolve().parents[1] / "results" / "tables" / "deviations.csv"
MONTHS = ("2023-01", "2023-04")
NUMBER = re.compile(r"[+-]?\d+\.\d+")


def test_every_element_has_a_toggle_or_a_reason_and_every_toggle_an_element():
    names = [e.toggle.name for e in ELEMENTS if e.toggle]
    assert len(set(names)) == len(names) and set(names) == set(TOGGLE_BY_NAME)
    for e in ELEMENTS:
        assert e.paper and e.authors and e.hab and e.why, e.element
        assert e.toggle or e.not_toggled, f"{e.element}: no toggle and no reason"


def test_effect_interval_paired_and_pooled():
    d, t = np.array([0.40, 0.42, 0.44]), np.array([0.45, 0.46, 0.50])
    eff, lo, hi = effect_interval(d, t, paired=True)
    diffs = t - d
    half = 4.302653 * diffs.std(ddof=1) / math.sqrt(3)
    assert eff == pytest.approx(diffs.mean()) and (lo, hi) == pytest.approx((eff - half, eff + half), rel=1e-5)
    # one toggled seed against three default seeds: the default's seed SD, t with 2 df, sqrt(1/3 + 1)
    eff, lo, hi = effect_interval(d, np.array([0.47]), paired=False)
    half = 4.302653 * d.std(ddof=1) * math.sqrt(1 / 3 + 1)
    assert eff == pytest.approx(0.05) and (lo, hi) == pytest.approx((0.05 - half, 0.05 + half), rel=1e-5)
    assert all(math.isnan(x) for x in effect_interval(np.array([0.4]), np.array([0.5]), paired=False)[1:])


def _fake_run(work: Path, twr: dict[str, list[float]], commit: str) -> None:
    """A toggle folder as the pipeline leaves it: the DQN's evaluation per month and seed."""
    (work / "results/tables").mkdir(parents=True)
    (work / "results/tables/policies.csv").write_text("month,policy\n")
    for month, seeds in twr.items():
        for k, value in enumerate(seeds):
            path = work / f"results/eval/{month}/dqn/seed{k}.csv"
            path.parent.mkdir(parents=True, exist_ok=True)
            # two counted episodes around the seed's mean and one not counted, which must not count
            pd.DataFrame({"twr50": [value - 0.01, value + 0.01, 0.0], "counted": [True, True, False]}).to_csv(path)
    record_run(work, commit, len(next(iter(twr.values()))))


@pytest.fixture
def record(tmp_path):
    """A small record: the default at three seeds, the decision-interval toggle at one, a doc to write."""
    root = tmp_path / "deviations"
    _fake_run(root / "default", {"2023-01": [0.391, 0.402, 0.413], "2023-04": [0.44, 0.45, 0.46]}, "aaa1111")
    _fake_run(root / "control_interval_paper", {"2023-01": [0.3], "2023-04": [0.5]}, "bbb2222")
    doc = tmp_path / "deviations.md"
    doc.write_text(f"# head\n\n{DOC_BEGIN}\nold\n{DOC_END}\n\ntail\n")
    csv = tmp_path / "deviations.csv"
    write_record(root, MONTHS, csv, doc)
    return read_record(csv), doc.read_text()


def test_record_has_a_row_per_element_and_measures_the_toggle(record):
    table, _ = record
    assert list(table["element"]) == [e.element for e in ELEMENTS]
    row = table.set_index("toggle_name").loc["control_interval_paper"]
    assert row["status"] == "measured" and (row["seeds_default"], row["seeds_toggled"]) == (3, 1)
    assert row["measured_at"] == "aaa1111 / bbb2222"
    assert row["default_2023-01"] == pytest.approx(0.402) and row["effect_2023-01"] == pytest.approx(-0.102)
    assert row["effect_lo_2023-01"] < row["effect_2023-01"] < row["effect_hi_2023-01"]
    other = table.set_index("toggle_name").loc["observation_paper"]
    assert other["status"].startswith("not measured yet") and math.isnan(other["effect_2023-01"])
    assert table[table["toggle_name"] == ""]["status"].str.startswith("not toggled: ").all()


def test_no_number_of_the_doc_block_disagrees_with_the_csv(record):
    table, text = record
    block = text[text.index(DOC_BEGIN):text.index(DOC_END)]
    assert text.startswith("# head") and text.rstrip().endswith("tail") and "\nold\n" not in text
    effects = block[block.index("**Measured effects**"):]
    rows = {line.split(" | ")[0].lstrip("| "): line for line in effects.splitlines() if line.startswith("| ")}
    for _, r in table[table["status"] == "measured"].iterrows():
        cells = rows[r["element"]].split(" | ")[-len(MONTHS):]
        for month, cell in zip(MONTHS, cells):
            cols = ("effect", "effect_lo", "effect_hi", "toggled", "default")
            expected = [round(float(r[f"{c}_{month}"]), 3) for c in cols if not math.isnan(r[f"{c}_{month}"])]
            assert [float(x) for x in NUMBER.findall(cell)] == expected, (r["element"], month, cell)


def test_splice_needs_one_block():
    with pytest.raises(ValueError, match="expected one"):
        splice_block("no markers", "x", "doc")
    assert splice_block(f"a{DOC_BEGIN}b{DOC_END}c", "X", "doc") == "aXc"


def test_committed_doc_quotes_no_measured_number_outside_its_generated_block():
    text = DOC.read_text()
    assert text.count(DOC_BEGIN) == 1 and text.count(DOC_END) == 1
    outside = text[:text.index(DOC_BEGIN)] + text[text.index(DOC_END):]
    # the block writes measured values with three decimals; none is typed by hand outside it
    assert not re.findall(r"\d\.\d{3}\b", outside), "a measured value typed outside the generated block"


@pytest.mark.skipif(not RESULTS_CSV.exists(), reason="no results/tables/deviations.csv in this checkout")
def test_committed_doc_block_is_the_csv():
    text = DOC.read_text()
    block = text[text.index(DOC_BEGIN):text.index(DOC_END) + len(DOC_END)]
    table = read_record(RESULTS_CSV)
    months = sorted({c.removeprefix("effect_") for c in table if re.fullmatch(r"effect_\d{4}-\d{2}", c)})
    assert block == doc_block(table, months), "docs/deviations.md is stale: hab deviations --table-only --doc docs/deviations.md"


def test_a_rerun_that_builds_more_adds_its_commit(tmp_path):
    record_run(tmp_path, "aaa1111", 1)
    record_run(tmp_path, "bbb2222", 3)
    record_run(tmp_path, "bbb2222", 3)
    assert measured_at(tmp_path) == "aaa1111, bbb2222"


def test_a_failed_run_is_recorded_as_failed_with_its_error(tmp_path):
    work = tmp_path / "threshold_authors"
    work.mkdir()
    assert run_failure(work) == ""  # never ran
    record_outcome(work, 1, "ValueError: no episode above 0.8")
    assert run_failure(work) == "ValueError: no episode above 0.8"
    record_outcome(work, 2)
    assert run_failure(work) == "exit status 2; see its snakemake.log"
    record_outcome(work, 0)
    assert run_failure(work) == ""


# -- the record file: package data, validated ------------------------------------------------------


def test_the_record_file_is_package_data_and_validated(tmp_path):
    import fnmatch
    import tomllib

    from hab.experiments.deviations import RECORD, RECORD_SCHEMA

    globs = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["hab"]
    for path in (RECORD, RECORD_SCHEMA):
        assert any(fnmatch.fnmatch(f"data/{path.name}", g) for g in globs), path
    assert load_elements() == ELEMENTS and len(ELEMENTS) > 20
    entries = yaml.safe_load(RECORD.read_text())["elements"]

    def bad(change, match):
        data = {"elements": [dict(e) for e in entries]}
        change(data["elements"])
        path = tmp_path / "record.yaml"
        path.write_text(yaml.safe_dump(data))
        with pytest.raises(ValueError, match=match):
            load_elements(path)

    bad(lambda es: es[0].pop("why"), r"record.yaml: elements/0: 'why' is a required property")
    bad(lambda es: es[0].update(not_toggled="both"), r"elements/0: .* is valid under each of")
    bad(lambda es: es[0].update(toggle={**es[0]["toggle"], "scope": "everything"}), r"elements/0/toggle/scope")
    bad(lambda es: es[1].update(toggle=es[0]["toggle"]), r"toggle name\(s\) \['control_interval_paper'\]")


# -- the runner: exit status and output files, never the log's text ---------------------------------


def _base(tmp_path: Path) -> Path:
    base = tmp_path / "base"
    for d in ("data", "results/winds", "results/models"):
        (base / d).mkdir(parents=True)
    return base


def _snakemake(rc: int = 0, writes: bool = True, log: str = ""):
    """A stand-in for the Snakemake subprocess: writes the targets named on its command line (or not),
    prints `log` and exits `rc`."""
    calls = []

    def run(cmd, stdout, stderr, env):  # noqa: ANN001, ANN202
        calls.append(cmd)
        work = Path(cmd[cmd.index("--directory") + 1])
        if writes:
            for target in (c for c in cmd if c.startswith("results/tables/")):
                (work / target).parent.mkdir(parents=True, exist_ok=True)
                (work / target).write_text(f"built by call {len(calls)}\n")
        stdout.write(log)
        return __import__("subprocess").CompletedProcess(cmd, rc)

    run.calls = calls
    return run


def test_the_runner_records_a_commit_only_when_the_tables_changed(tmp_path, monkeypatch):
    from hab.commands import deviations as C
    from hab.experiments import deviations as D

    base, root = _base(tmp_path), tmp_path / "base/results/deviations"
    t = TOGGLE_BY_NAME["arena_300"]
    extra = {"train": {"seeds": 2}, "eval": {"policies": ["dqn"]}}
    files = [tmp_path / "config.yaml", tmp_path / "overlay.yaml"]
    commits = iter(["aaa1111", "bbb2222", "ccc3333"])
    monkeypatch.setattr(D, "git_commit", lambda: next(commits))
    # "Nothing to be done" in the log of a run that built the tables must not matter
    first = _snakemake(log="Nothing to be done (all requested files are present and up to date).\n")
    assert C.run_toggle(t, base, root, extra, 1, files, runner=first)
    cmd = first.calls[0]
    assert cmd[cmd.index("--configfile") + 1:cmd.index("--configfile") + 4] == [
        str(files[0]), str(files[1]), str(root / "arena_300" / "overlay.yaml")]
    assert measured_at(root / "arena_300") == "aaa1111" and run_failure(root / "arena_300") == ""
    # a rerun that rebuilt nothing leaves the record; one that rebuilt adds its commit
    assert C.run_toggle(t, base, root, extra, 1, files, runner=_snakemake(writes=False))
    assert measured_at(root / "arena_300") == "aaa1111"
    assert C.run_toggle(t, base, root, extra, 1, files, runner=_snakemake())
    assert measured_at(root / "arena_300") == "aaa1111, ccc3333"


def test_the_runner_reads_a_failure_from_the_exit_status(tmp_path, monkeypatch):
    from hab.commands import deviations as C
    from hab.experiments import deviations as D

    monkeypatch.setattr(D, "git_commit", lambda: "aaa1111")
    base, root = _base(tmp_path), tmp_path / "base/results/deviations"
    t, extra = TOGGLE_BY_NAME["threshold_authors"], {"train": {"seeds": 1}, "eval": {"policies": ["dqn"]}}
    log = "Building DAG\nValueError: no episode above 0.8\nWorkflowError:\n"
    assert not C.run_toggle(t, base, root, extra, 1, [], runner=_snakemake(rc=1, writes=False, log=log))
    assert run_failure(root / t.name) == "ValueError: no episode above 0.8"
    assert not (root / t.name / "run.json").exists()
    # exit 0 but a target missing: a failure too, whatever the log says
    assert not C.run_toggle(t, base, root, extra, 1, [], runner=_snakemake(writes=False, log="Finished job 0.\n"))
    assert "without ['results/tables/policies.csv'" in run_failure(root / t.name)


# -- the base run's config: quick mode and the record's months ----------------------------------------


def test_quick_scores_uses_the_base_runs_config(tmp_path, monkeypatch):
    """The base run's months and score settings, not the packaged defaults (which name four months
    whose score files this base run does not have)."""
    import hab.score.tables as S
    import hab.winds.cube as W
    from hab.experiments.quick_toggles import quick_scores

    cfg = load_config().with_({"months": ["2023-07"], "score": {"table_filter": "forecast"}})
    results = tmp_path / "results"
    fs = np.array([0.0, 0.2, 0.4, 0.0, 0.6])
    scores = pd.DataFrame({"lat": 32.0, "lon": -111.0, "start_time": pd.date_range("2023-07-01", periods=5, tz="UTC"),
                           "fs_forecast": fs, "fs_synthetic": [0.1, 0.0, 0.5, 0.3, 0.7]})
    S.write_scores(scores, results / "score" / "2023-07.csv")
    seen = []
    monkeypatch.setattr(S, "score_month", lambda fc, syn, c, rng: seen.append(c) or scores.assign(fs_forecast=fs / 2))
    monkeypatch.setattr(W, "open_cube", lambda path, kind: type("Cube", (), {"load": lambda self: None})())
    table = quick_scores(results, cfg).set_index("toggle")
    assert list(table["month"]) == ["2023-07"] * 3
    # the base run's own Table 4 filter (forecast > 0) for the default and the lookups toggle
    assert table.loc["default", "synthetic_mean"] == pytest.approx(np.mean([0.0, 0.5, 0.7]))
    assert table.loc["table4_filter", "synthetic_mean"] == pytest.approx(np.mean([0.0, 0.5, 0.7]))
    assert table.loc["fs_lookups", "forecast_mean"] == pytest.approx(np.mean([0.1, 0.2, 0.3]))
    (c,) = seen  # scored again only for the lookups toggle, with the base config under its overlay
    assert c.months == ("2023-07",) and tuple(c.score.lookup_hours) == (0, 6, 12, 18)


def test_the_record_has_the_base_configs_months(tmp_path):
    from hab.cli import main
    from hab.core.config import DEFAULT_CONFIG

    overlay = tmp_path / "two_months.yaml"
    overlay.write_text(yaml.safe_dump({"months": list(MONTHS)}))
    out = tmp_path / "again.csv"
    rc = main(["deviations", "--base", str(tmp_path / "base_unused"), "--table-only", "--out", str(out),
               "--config", str(DEFAULT_CONFIG), "--config", str(overlay)])
    assert rc == 0
    months = sorted({c.removeprefix("effect_") for c in read_record(out) if re.fullmatch(r"effect_\d{4}-\d{2}", c)})
    assert months == list(MONTHS)
