import pytest

from hab.core.config import ConfigError, deep_merge, from_dict, load_config
from hab.core.months import month_times, parse_month


def _data():
    import yaml

    from hab.core.config import DEFAULT_CONFIG

    return yaml.safe_load(DEFAULT_CONFIG.read_text())


def test_default_config_loads(cfg):
    assert cfg.source == "offline"
    assert cfg.months == ("2023-01", "2023-04", "2023-07", "2023-10")
    assert cfg.station("TUS").wmo == 72274
    assert cfg.era5.pressure_levels_hpa == (20, 30, 50, 70, 100, 125, 150)


def test_unknown_key_is_an_error_naming_it():
    data = _data()
    data["winds"]["smoothing_sigma"] = 3
    with pytest.raises(ConfigError, match="smoothing_sigma"):
        from_dict(data)


def test_bad_month_is_an_error():
    data = _data()
    data["months"] = ["2023-13"]
    with pytest.raises(ConfigError, match="months"):
        from_dict(data)
    with pytest.raises(ConfigError, match="2023-7"):
        parse_month("2023-7")


def test_wrong_type_is_an_error():
    data = _data()
    data["sim"]["steps"] = "many"
    with pytest.raises(ConfigError, match="sim.steps"):
        from_dict(data)


def test_hash_changes_with_section():
    data = _data()
    a = from_dict(data)
    b = from_dict(deep_merge(data, {"winds": {"timewarp_hours": 6.0}}))
    assert a.hash("winds") != b.hash("winds")
    assert a.hash("sim") == b.hash("sim")


def test_month_times():
    t = month_times("2023-02", (0, 12))
    assert len(t) == 56 and str(t[0]) == "2023-02-01 00:00:00" and str(t[-1]) == "2023-02-28 12:00:00"


def test_load_config_overlay(tmp_path):
    p = tmp_path / "o.yaml"
    p.write_text("months: ['2023-07']\nsim: {steps: 10}\n")
    from hab.core.config import DEFAULT_CONFIG

    c = load_config(DEFAULT_CONFIG, p)
    assert c.months == ("2023-07",) and c.sim.steps == 10 and c.sim.dt_s == 60.0


def test_schema_choices_are_the_registries():
    """The schema's enums of policies, rewards, learners and sounding services are the library's
    registries (the schema cannot offer a name the code does not know, or miss one it does)."""
    import yaml

    from hab.agents.learners import LEARNERS
    from hab.core.config import SCHEMA
    from hab.evaluation import registry
    from hab.sim.reward import REWARDS
    from hab.sources.plan import SERVICES

    props = yaml.safe_load(SCHEMA.read_text())["properties"]

    def enum(*path: str) -> list[str]:
        node = props
        for key in path:
            node = node[key]["properties"] if key != path[-1] else node[key]
        return node["items"]["enum"] if "items" in node else node["enum"]

    assert enum("eval", "policies") == list(registry.names())
    assert enum("sim", "reward") == list(REWARDS)
    assert enum("train", "algorithm") == list(LEARNERS)
    assert enum("soundings", "service") == list(SERVICES)
