"""The policy registry: one entry makes a policy known to the factory, the rules, the command line
and the tables, with no other edit."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from hab.core.layout import Layout
from hab.evaluation import registry
from hab.evaluation.registry import PolicySpec

REPO = Path(__file__).resolve().parents[1]


class AscendPolicy:
    """A throw-away policy: always ascend."""

    name = "always_up"

    def reset(self, sim):
        pass

    def act(self, obs, sim):
        return np.full(len(obs), 2, dtype=np.int64)


def _always_up(ctx):
    return lambda b: AscendPolicy()


@pytest.fixture
def always_up():
    spec = registry.register(PolicySpec("always_up", "baseline", _always_up, ("eval.greedy_tolerance_m",), order=5))
    yield spec
    registry.unregister("always_up")


def test_a_registered_policy_flows_into_the_factory_files_keys_cli_and_table_order(always_up, cfg):
    from hab.commands.evaluate import register as register_cli
    from hab.evaluation.episodes import make_policy_factory

    assert isinstance(make_policy_factory("always_up", "2023-07", cfg, None, None)(0), AscendPolicy)
    lay = Layout("results")
    assert registry.eval_files("always_up", "2023-07", lay, [0, 1]) == ["results/eval/2023-07/always_up.csv"]
    assert registry.policy_config_keys("always_up") == ("eval.greedy_tolerance_m",)
    assert "always_up" in registry.names("baseline") and "always_up" not in registry.names("learned")
    # order 5 ties with greedy's: the order given breaks the tie; unknown names go last
    assert registry.display_order(["oracle", "always_up", "greedy", "dqn"]) == ["dqn", "always_up", "greedy", "oracle"]
    assert registry.display_order(["x", "greedy", "always_up"]) == ["greedy", "always_up", "x"]
    import argparse

    parser = argparse.ArgumentParser()
    register_cli(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["evaluate", "run", "2023-07", "always_up"])
    assert args.policy == "always_up"


def test_kinds_files_and_models():
    lay = Layout("r")
    dqn, ens, tuned, greedy = (registry.get(p) for p in ("dqn", "dqn_ensemble", "dqn_tuned", "greedy"))
    assert [str(p) for p in dqn.files(lay, "2023-01", [0, 1])] == ["r/eval/2023-01/dqn/seed0.csv",
                                                                   "r/eval/2023-01/dqn/seed1.csv"]
    assert [str(p) for p in ens.files(lay, "2023-01", [0, 1])] == ["r/eval/2023-01/dqn_ensemble.csv"]
    assert [str(p) for p in ens.models(lay, "2023-01", [0, 1])] == ["r/models/2023-01/seed0/dqn.zip",
                                                                    "r/models/2023-01/seed1/dqn.zip"]
    assert [str(p) for p in tuned.models(lay, "2023-01", [1])] == ["r/models/2023-01/tuned/seed1/dqn.zip"]
    assert greedy.models(lay, "2023-01", [0]) == [] and not greedy.per_seed
    with pytest.raises(ValueError, match="unknown policy 'nope'"):
        registry.get("nope")
    with pytest.raises(ValueError, match="registered already"):
        registry.register(PolicySpec("dqn", "learned", _always_up))
    with pytest.raises(ValueError, match="kind"):
        PolicySpec("x", "teacher", _always_up)


def test_evaluation_seeds_are_found_through_the_layout_in_seed_order(tmp_path):
    lay = Layout(tmp_path)
    for k in (10, 2, 0):
        p = lay.evaluation("2023-01", "dqn", k)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("")
    (p.parent / "seedx.csv").write_text("")  # not a seed's file
    assert list(lay.evaluation_seeds("2023-01", "dqn")) == [0, 2, 10]
    assert registry.get("dqn").found_files(lay, "2023-01") == [lay.evaluation("2023-01", "dqn", k) for k in (0, 2, 10)]
    assert lay.evaluation_seeds("2023-02", "dqn") == {}


@pytest.mark.slow
def test_the_workflow_builds_a_registered_policy_with_no_other_edit(tmp_path):
    """A policy registered before the workflow loads gets its evaluation job (dry run), its rule's
    config parameter holding its keys."""
    script = textwrap.dedent(f"""
        import sys
        from hab.evaluation import registry
        registry.register(registry.PolicySpec("always_up", "baseline", lambda ctx: None, ("eval.greedy_tolerance_m",)))
        from snakemake.cli import main
        sys.argv = ["snakemake", "-s", {str(REPO / "Snakefile")!r}, "--directory", {str(tmp_path)!r},
                    "--configfile", {str(REPO / ".test" / "config.yaml")!r}, "-n", "-c1",
                    "results/eval/2023-07/always_up.csv"]
        main()
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=REPO)
    log = out.stdout + out.stderr
    assert out.returncode == 0, log[-4000:]
    assert "rule evaluate_baseline:" in log and "results/eval/2023-07/always_up.csv" in log
