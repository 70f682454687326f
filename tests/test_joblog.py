"""A Snakemake job's log: stdout, stderr and (when asked) logging go to the file, appended or not."""

from __future__ import annotations

import logging
import sys

from hab.core.joblog import job_log


def test_stdout_stderr_and_logging_go_to_the_log(tmp_path):
    path = tmp_path / "job.log"
    before = sys.stdout, sys.stderr
    with job_log(path, log_format="timed"):
        print("out")
        print("err", file=sys.stderr)
        logging.getLogger("hab.test").info("info line")
    text = path.read_text().splitlines()
    assert text[:2] == ["out", "err"] and text[2].endswith(" hab.test: info line") and text[2][:4].isdigit()
    assert (sys.stdout, sys.stderr) == before  # restored after the block


def test_append_keeps_an_earlier_run_and_plain_logging(tmp_path):
    path = tmp_path / "job.log"
    with job_log(path):
        print("first")
    with job_log(path, append=True, log_format="plain"):
        logging.getLogger("hab.test").info("second")
    assert path.read_text().splitlines() == ["first", "INFO:hab.test:second"]
    with job_log(path):
        print("fresh")
    assert path.read_text() == "fresh\n"
