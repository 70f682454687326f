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


# ----------------------------------------------------------------------------- roles and defaults


def test_the_key_lists_are_derived_from_the_roles_and_unmoved(cfg):
    """Every list of config keys is `keys_with` of a role; each equals its hand-written predecessor
    (unhashed keys aside: `Config.values`, which each list feeds, drops them), and a study keeps its name."""
    import hashlib
    import json

    from hab.agents.studies import NOT_IN_STUDY, SEARCH_SPACE, STUDY_SECTIONS, model_keys, study_name
    from hab.core.config import NOT_HASHED, keys_with
    from hab.evaluation import registry

    data = cfg.to_dict()
    learned = ("sim.observation", "sim.history_steps", "sim.control_interval_steps")
    before = {
        "model": ("seed", "source", "sim", "score.n_bins", "score.min_speed_ms", "score.lookup_hours",
                  "winds.time_interpolation",
                  *(f"train.{k}" for k in data["train"] if k not in ("seeds", "device", "torch_threads"))),
        "episodes": ("seed", *(f"sim.{k}" for k in data["sim"] if f"sim.{k}" not in learned), "score.n_bins",
                     "score.min_speed_ms", "score.lookup_hours", "winds.time_interpolation", "eval.episodes",
                     "eval.score_threshold", "eval.all_episodes", "eval.batch_size"),
        "resumable": ("train.checkpoint_every_steps", "train.curve_every_steps"),
        "learned": learned,
    }
    assert NOT_HASHED == ("sim.threads", "regions")
    assert model_keys(cfg) == keys_with("model") and registry.LEARNED_SIM_KEYS == keys_with("learned")
    for name, keys in before.items():
        assert sorted(keys_with(name)) == sorted(k for k in keys if k not in NOT_HASHED), name
        assert cfg.values(*keys_with(name)) == cfg.values(*keys), name
    not_in_study = {"tune": ("trials", "storage"), "train": ("seeds", "device", "torch_threads"), "sim": ("threads",)}
    sections = ("source", "seed", "region", "stations", "offline", "winds", "score", "sim", "train", "tune")
    assert STUDY_SECTIONS == sections
    assert sorted(NOT_IN_STUDY) == sorted(f"{s}.{k}" for s, ks in not_in_study.items() for k in ks
                                          if f"{s}.{k}" not in NOT_HASHED)
    kept = {k: data[k] for k in sections}
    for section, keys in not_in_study.items():
        for key in keys:
            kept[section].pop(key)
    blob = json.dumps({**kept, "search_space": SEARCH_SPACE}, sort_keys=True, separators=(",", ":")).encode()
    assert study_name(cfg, "2023-07") == f"hab-dqn-2023-07-{hashlib.sha256(blob).hexdigest()[:12]}"
    with pytest.raises(ValueError, match="unknown config role 'modle'"):
        keys_with("modle")


def test_each_default_is_config_yaml_s_and_none_where_the_schema_requires_the_key():
    """The dataclasses write no default of their own: a section built empty is config.yaml's, and a key
    the schema requires has none."""
    import dataclasses

    from hab.core import config as C

    packaged = load_config()
    for f in dataclasses.fields(C.Config):
        value = getattr(packaged, f.name)
        if dataclasses.is_dataclass(value) and f.name != "region":
            assert type(value)() == value, f.name
    assert C.Region(*(getattr(packaged.region, k) for k in ("lat_min", "lat_max", "lon_min", "lon_max"))) == packaged.region
    required = _schema_required()
    assert C.Config(**{k: getattr(packaged, k) for k in required}) == packaged.with_("regions", {})
    for tp, path in ((C.Config, ""), (C.Region, "region")):
        no_default = [f.name for f in dataclasses.fields(tp)
                      if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
        assert no_default == _schema_required(path), path


def _schema_required(path: str = "") -> list[str]:
    import yaml

    from hab.core.config import SCHEMA

    node = yaml.safe_load(SCHEMA.read_text())
    for part in filter(None, path.split(".")):
        node = node["properties"][part]
    return node["required"]


def test_the_schema_keys_are_the_dataclass_fields():
    """config/schema.yaml and the dataclasses name the same keys, section by section, and the same
    choices where a field is a Literal."""
    import dataclasses
    import typing

    import yaml

    from hab.core.config import SCHEMA, Config

    schema = yaml.safe_load(SCHEMA.read_text())

    def props(node: dict) -> dict:
        if "$ref" in node:
            node = schema["$defs"][node["$ref"].rsplit("/", 1)[1]]
        return node.get("properties") or node.get("items", {}).get("properties", {})

    def walk(tp: type, node: dict, where: str) -> int:
        hints = typing.get_type_hints(tp)
        assert sorted(f.name for f in dataclasses.fields(tp)) == sorted(props(node)), where
        nested = 0
        for name, sub in hints.items():
            if typing.get_origin(sub) is typing.Literal:
                assert list(typing.get_args(sub)) == props(node)[name]["enum"], f"{where}.{name}"
            inner = typing.get_args(sub)[0] if typing.get_origin(sub) is tuple else sub
            if dataclasses.is_dataclass(inner):
                nested += 1 + walk(inner, props(node)[name], f"{where}.{name}")
        return nested

    assert walk(Config, schema, "config") > 15


def test_a_bad_default_names_the_packaged_file_line_and_column(tmp_path, monkeypatch):
    import re

    from hab.core import config as C

    text = C.DEFAULT_CONFIG.read_text()
    assert "\n  steps: 1200\n" in text
    bad = tmp_path / "config.yaml"
    bad.write_text(text.replace("\n  steps: 1200\n", "\n  steps: many\n"))
    line = bad.read_text().splitlines().index("  steps: many") + 1
    monkeypatch.setattr(C, "DEFAULT_CONFIG", bad)
    C._packaged.cache_clear()
    try:
        with pytest.raises(ConfigError, match=rf"^config file {re.escape(str(bad))} at line {line}, column 10: "
                                              r"sim\.steps: expected an integer, got 'many'$"):
            C.section("sim")(type("Sim", (C.Settings,), {"__annotations__": {"steps": "int"}}))
    finally:
        C._packaged.cache_clear()


def test_a_default_has_one_home():
    """A default written in the code beside config.yaml's is refused, and so is a key that neither holds."""
    from hab.core import config as C

    with pytest.raises(TypeError, match=r"Sim\.steps: a default in the code and one in .*config\.yaml; keep one"):
        C.section("sim")(type("Sim", (C.Settings,), {"__annotations__": {"steps": "int"}, "steps": 5}))
    with pytest.raises(ConfigError, match=r"config\.yaml lacks sim\.stepz: each key the schema does not require"):
        C.section("sim")(type("Sim", (C.Settings,), {"__annotations__": {"stepz": "int"}}))


# ----------------------------------------------------------------------------- with_


def test_with_changes_dotted_keys_and_overlays_as_a_loaded_config_would_hold_them(cfg):
    from hab.core.config import Region

    c = cfg.with_("train.torch_threads", 2, "sim.steps", 20, "score.lookup_hours", [0, 6])
    assert (c.train.torch_threads, c.sim.steps, c.score.lookup_hours) == (2, 20, (0.0, 6.0))
    assert c.sim.dt_s == cfg.sim.dt_s and cfg.sim.steps == 1200  # the rest kept; cfg itself unchanged
    assert c == load_config().with_({"sim": {"steps": 20, "control_interval_steps": 1}, "score": {"lookup_hours": [0, 6]},
                                     "train": {"torch_threads": 2}})
    assert cfg.with_("train.dqn.gamma", 0.9).train.dqn == {**cfg.train.dqn, "gamma": 0.9}
    assert cfg.with_({"train": {"dqn": {"gamma": 0.9}}}) == cfg.with_("train.dqn.gamma", 0.9)
    assert cfg.with_("sim.steps", 20).sim == cfg.sim.with_("steps", 20)  # a section's own keys
    box = Region(35.0, 40.0, -90.0, -80.0)
    assert cfg.with_("region", box).region == box and cfg.with_("sim.dt_s", 30).sim.dt_s == 30.0


def test_with_refuses_an_unknown_key_or_a_wrong_type_naming_the_key(cfg):
    with pytest.raises(ConfigError, match=r"^config train\.torch_thread: unknown key; allowed: \[.*'torch_threads'"):
        cfg.with_("train.torch_thread", 2)
    with pytest.raises(ConfigError, match=r"^config train\.torch_thread: unknown key"):
        cfg.with_({"train": {"torch_thread": 2}})
    with pytest.raises(ConfigError, match=r"^config sim\.steps\.x: no such key \(sim\.steps holds a value"):
        cfg.with_("sim.steps.x", 1)
    with pytest.raises(ConfigError, match=r"^config sim\.steps: expected an integer, got '20'"):
        cfg.with_("sim.steps", "20")
    with pytest.raises(ConfigError, match=r"^config soundings\.retries: expected an integer, got 1\.5"):
        cfg.soundings.with_("retries", 1.5)
    with pytest.raises(ConfigError, match=r"^config sim\.reward: 'gogle' is not one of"):
        cfg.with_("sim.reward", "gogle")
    with pytest.raises(ConfigError, match=r"config sim\.inner_radius_km: 50 km must be below sim\.radius_km"):
        cfg.with_("sim.inner_radius_km", 50.0)  # the cross-section rules too
    assert cfg.with_("tune.trials", 0).tune.trials == 0  # the schema's bounds are a file's ...
    with pytest.raises(ConfigError, match=r"^config tune\.trials: 0 is less than the minimum of 1"):
        cfg.with_("tune.trials", 0, validate=True)  # ... unless asked
    with pytest.raises(TypeError, match="each followed by its value"):
        cfg.with_("sim.steps")
