"""The profiles are what they say: every key names its source, and each validates over the default."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from hab.core.config import DEFAULT_CONFIG, load_config

CONFIG = Path(__file__).resolve().parents[1] / "config"
PROFILES = ("paper.yaml", "authors.yaml")
# a source: a part of the paper, or one of the authors' files (named by the repository)
SOURCE = re.compile(r"Sec\. \d|Table \d|Eqs?\. \d|RL-HAB")
KEY = re.compile(r"^(?P<indent>\s*)(?P<key>[A-Za-z_]\w*):(?P<value>[^#]*)(?P<comment>#.*)?$")


def leaf_lines(text: str) -> list[tuple[int, str, str]]:
    """(line number, key, comment of the line or the line above) of every key holding a value."""
    lines = text.splitlines()
    out = []
    for i, line in enumerate(lines):
        m = KEY.match(line)
        if m is None or not m["value"].strip():
            continue  # a comment, a blank line or a mapping's opening key
        above = lines[i - 1].strip() if i > 0 else ""
        comment = m["comment"] or (above if above.startswith("#") else "")
        out.append((i + 1, m["key"], comment))
    return out


def leaf_count(node: object) -> int:
    """Keys holding a value in a loaded YAML mapping (a flow mapping such as {mean, sd} counts once)."""
    if not isinstance(node, dict):
        return 1
    if all(not isinstance(v, dict) for v in node.values()) and set(node) <= {"mean", "sd"}:
        return 1
    return sum(leaf_count(v) for v in node.values())


@pytest.mark.parametrize("name", PROFILES)
def test_every_key_names_its_source(name):
    text = (CONFIG / name).read_text()
    leaves = leaf_lines(text)
    assert len(leaves) == sum(leaf_count(v) for v in yaml.safe_load(text).values())
    unsourced = [f"{name}:{n} {key}" for n, key, comment in leaves if not SOURCE.search(comment)]
    assert not unsourced, f"keys without a source comment: {unsourced}"


def test_a_key_without_a_comment_is_found():
    text = "sim:\n  # Table 1\n  stay_ms: {mean: 0, sd: 1.25}\n  arena_km: 150\n"
    assert [(k, bool(SOURCE.search(c))) for _, k, c in leaf_lines(text)] == [("stay_ms", True), ("arena_km", False)]


def test_profiles_validate_over_the_default():
    paper = load_config(DEFAULT_CONFIG, CONFIG / "paper.yaml")
    authors = load_config(DEFAULT_CONFIG, CONFIG / "paper.yaml", CONFIG / "authors.yaml")
    load_config(DEFAULT_CONFIG, CONFIG / "authors.yaml")
    # the paper's explicit values stay in paper.yaml; authors.yaml departs from them
    assert (paper.sim.stay_ms["sd"] if isinstance(paper.sim.stay_ms, dict) else paper.sim.stay_ms.sd) == 1.25
    assert (paper.sim.arena_km, paper.sim.altitude_max_m, paper.sim.cliff_base) == (150.0, 25000.0, 2.0)
    assert (authors.sim.arena_km, authors.sim.altitude_max_m, authors.sim.c_cliff) == (300.0, 25500.0, 0.8)
    assert paper.sim.control_interval_steps == 1 and paper.sim.observation == "paper"


def test_authors_profile_holds_only_departures_from_paper_yaml():
    paper = load_config(DEFAULT_CONFIG, CONFIG / "paper.yaml").to_dict()
    authors = yaml.safe_load((CONFIG / "authors.yaml").read_text())

    def same(overlay: dict, base: dict, path: str = "") -> list[str]:
        found = []
        for k, v in overlay.items():
            if isinstance(v, dict) and isinstance(base.get(k), dict) and set(v) != {"mean", "sd"}:
                found += same(v, base[k], f"{path}{k}.")
            elif base.get(k) == v:
                found.append(f"{path}{k}")
        return found

    assert not same(authors, paper), "authors.yaml repeats paper.yaml's value"


def test_the_converged_oracle_overlay_changes_the_oracle_and_nothing_else():
    base = load_config(DEFAULT_CONFIG).to_dict()
    bound = load_config(DEFAULT_CONFIG, CONFIG / "oracle_converged.yaml").to_dict()
    base_oracle = base["eval"]["oracle"]
    assert bound["eval"].pop("oracle") != base["eval"].pop("oracle")
    assert bound == base
    oracle = load_config(DEFAULT_CONFIG, CONFIG / "oracle_converged.yaml").eval.oracle
    assert oracle.segments > 1 and oracle.candidates > load_config(DEFAULT_CONFIG).eval.oracle.candidates
    # the paper-scale command of the README puts it after config/paper.yaml, which sets no oracle
    paper = load_config(DEFAULT_CONFIG, CONFIG / "paper.yaml").to_dict()
    both = load_config(DEFAULT_CONFIG, CONFIG / "paper.yaml", CONFIG / "oracle_converged.yaml")
    assert paper["eval"].pop("oracle") == base_oracle and both.eval.oracle == oracle
    both_dict = both.to_dict()
    both_dict["eval"].pop("oracle")
    assert both_dict == paper
