"""Per-stage job times from the rules' benchmark files (hab.report.timings)."""

from __future__ import annotations

import json
import math

from hab.report.timings import benchmark_summary, format_minutes, main, recorded_stage_times, stage_markdown, stage_times


def _tsv(path, s: float, cpu: float | None = None) -> None:  # noqa: ANN001
    path.parent.mkdir(parents=True, exist_ok=True)
    head, row = "s\th:m:s\tmax_rss", f"{s}\t0:00:{int(s) % 60}\t100"
    if cpu is not None:
        head, row = head + "\tcpu_time", row + f"\t{cpu}"
    path.write_text(f"{head}\n{row}\n")


def test_stages_group_the_rules_benchmark_files(tmp_path) -> None:  # noqa: ANN001
    rules = tmp_path / "benchmarks" / "rules"
    _tsv(rules / "train" / "2023-07" / "seed0.tsv", 100.0, 90.0)
    _tsv(rules / "train" / "2023-07" / "seed1.tsv", 120.0, 95.0)
    _tsv(rules / "train" / "2023-07" / "tuned" / "seed0.tsv", 500.0, 400.0)  # not the demo's
    _tsv(rules / "eval" / "2023-07" / "greedy.tsv", 10.0, 9.0)
    _tsv(rules / "model_variation.tsv", 3.0)
    table = stage_times(tmp_path).set_index("part")
    assert list(table.index) == ["model variation", "training", "evaluation"]
    assert table.loc["training", "jobs"] == 2 and table.loc["training", "job_s_sum"] == 220.0
    assert table.loc["training", "job_s_max"] == 120.0 and table.loc["training", "cpu_s_sum"] == 185.0
    assert math.isnan(table.loc["model variation", "cpu_s_sum"])
    md = stage_markdown(stage_times(tmp_path))
    assert "| training | 2 | 3.7 min | 120 s | 185 s |" in md and "| model variation | 1 | 0.1 min | 3 s |  |" in md


def test_an_empty_part_has_no_jobs(tmp_path) -> None:  # noqa: ANN001
    _tsv(tmp_path / "a.tsv", 12.5)
    table = benchmark_summary({"x": [tmp_path / "a.tsv"], "none": []}).set_index("part")
    assert table.loc["x", "job_s_sum"] == 12.5 and table.loc["none", "jobs"] == 0


def test_the_demo_records_its_wall_time(tmp_path, capsys) -> None:  # noqa: ANN001
    _tsv(tmp_path / "benchmarks" / "rules" / "score" / "2023-07.tsv", 7.0, 6.0)
    main(["--results", str(tmp_path), "--wall-s", "833.4", "--commit", "abc1234"])
    out = capsys.readouterr().out
    assert "make demo: 13 min 53 s wall time" in out and "| forecast scores | 1 |" in out
    record = json.loads((tmp_path / "benchmarks" / "demo.json").read_text())
    assert record["wall_s"] == 833.4 and record["commit"] == "abc1234"
    assert format_minutes(42.4) == "42 s" and format_minutes(60) == "1 min 0 s"


def test_the_demo_record_keeps_its_own_stage_table_when_other_targets_add_jobs(tmp_path) -> None:  # noqa: ANN001
    """`other_years` and `paper_experiments` write benchmark files into the same stage folders after
    the demo: the README's table is the one recorded at the demo's end."""
    rules = tmp_path / "benchmarks" / "rules"
    _tsv(rules / "eval" / "2023-07" / "greedy.tsv", 10.0, 9.0)
    main(["--results", str(tmp_path), "--wall-s", "60", "--commit", "abc1234"])
    _tsv(rules / "eval" / "2022-07" / "greedy.tsv", 30.0, 9.0)  # another target's job, later
    record = json.loads((tmp_path / "benchmarks" / "demo.json").read_text())
    assert recorded_stage_times(record, tmp_path).set_index("part").loc["evaluation", "jobs"] == 1
    assert stage_times(tmp_path).set_index("part").loc["evaluation", "jobs"] == 2
    assert recorded_stage_times({"wall_s": 60}, tmp_path).set_index("part").loc["evaluation", "jobs"] == 2
