"""CITATION.cff is valid Citation File Format 1.2.0 and cites the paper hab reproduces.

Validated against the CFF 1.2.0 JSON Schema carried in tests/fixtures/cff/ (the check
`cffconvert --validate` makes), with `jsonschema`; no network.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SCHEMA = json.loads((REPO / "tests" / "fixtures" / "cff" / "schema-1.2.0.json").read_text())
PAPER_TITLE = ("Seasonal Station-Keeping of Short Duration High Altitude Balloons using Deep "
               "Reinforcement Learning")


def _cff() -> dict:
    return yaml.safe_load((REPO / "CITATION.cff").read_text())


def test_citation_file_is_valid_cff_1_2_0() -> None:
    cff = _cff()
    assert cff["cff-version"] == "1.2.0"
    jsonschema.validate(cff, SCHEMA)


def test_the_schema_check_can_fail() -> None:
    cff = _cff()
    broken = {k: v for k, v in cff.items() if k != "authors"}
    with pytest.raises(jsonschema.ValidationError, match="authors"):
        jsonschema.validate(broken, SCHEMA)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**cff, "preferred-citation": {**cff["preferred-citation"], "type": "paper"}}, SCHEMA)


def test_it_cites_the_paper_and_matches_the_package() -> None:
    cff = _cff()
    paper = cff["preferred-citation"]
    assert paper["title"] == PAPER_TITLE
    assert [a["family-names"] for a in paper["authors"]] == ["Schuler", "Prasad", "Kiselev", "Sofge"]
    assert {a["affiliation"] for a in paper["authors"]} == {"U.S. Naval Research Laboratory"}
    project = (REPO / "pyproject.toml").read_text()
    assert f'version = "{cff["version"]}"' in project and f'license = "{cff["license"]}"' in project
