"""The typed configuration of the pipeline, loaded once and passed down.

`config/config.yaml` is validated against `config/schema.yaml` (Snakemake does this at start
with `snakemake.utils.validate`; `load_config` does the same for library and CLI users), then
turned into the frozen dataclasses below. Nothing here is global or mutable: every stage takes
the `Config` (or the one section it needs) as an argument.

One home per fact:
- a default lives in `config/config.yaml` only: each dataclass below (`section`) takes its fields'
  defaults from the packaged copy of that file (none where the schema requires the key);
- a key's role (hashed, model, study, ...: `ROLES`) lives on its field (`role`, and a section's own
  roles); every list of keys (`NOT_HASHED`, `hab.agents.studies.model_keys`, the workflow's
  `EVAL_KEYS`, ...) is derived from them by `keys_with`;
- a changed value is made by `with_` (`cfg.with_("train.torch_threads", 2)`), checked as a
  loaded one is.

Units are in the field names: `_m` metres, `_km` kilometres, `_ms` m/s, `_s` seconds,
`_hpa` hectopascal, `_deg` degrees.

Why one module of ~650 lines: most of it is the frozen dataclass of each config section, one
screen each, kept together so that they can be read against `config/schema.yaml` in one place;
the roles, the loader, the converter, merge and cross-section checks that build them are the rest.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import importlib.resources
import json
import re
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Self

import yaml

from hab.core.errors import ConfigError

REPO_ROOT = Path(__file__).resolve().parents[3]
# Shipped as package data (src/hab/data/*.yaml link to config/*.yaml, which setuptools copies into
# the wheel), so an installed hab finds the same defaults and schema as the Snakemake workflow.
DEFAULT_CONFIG = Path(str(importlib.resources.files("hab") / "data" / "config.yaml"))
SCHEMA = Path(str(importlib.resources.files("hab") / "data" / "schema.yaml"))

# The packaged schema and defaults are parsed with libyaml's safe loader where PyYAML has it (the
# same documents, about ten times faster than the pure-Python one: every pipeline job builds a
# config); a user's files keep the pure-Python loader, whose errors name the line and column.
_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


# ---------------------------------------------------------------------------------------------
# The packaged files
# ---------------------------------------------------------------------------------------------


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping in a YAML config file; ConfigError naming the file (and line and column) if unusable."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"config file {p} is a directory; give a YAML file such as config/config.yaml")
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file {p} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config file {p} cannot be read: {exc}") from None
    try:
        loaded = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        what = str(exc.problem or "")
        ctx = exc.context_mark
        if exc.context and ctx is not None and ctx is not mark:
            what += f" ({exc.context} started at line {ctx.line + 1}, column {ctx.column + 1})"
        raise ConfigError(f"config file {p} is not valid YAML{where}: {what}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {p} is not valid YAML: {exc}") from None
    if not isinstance(loaded, dict):
        raise ConfigError(f"config file {p} must hold a mapping of keys (got {type(loaded).__name__})")
    return loaded


def _located(path: Path, key: str) -> str:
    """"config file PATH at line L, column C": where the dotted `key` (list items as [i]) stands in it."""
    try:
        node = yaml.compose(path.read_text())
        for part in re.findall(r"[^.\[\]]+", key):
            node = node.value[int(part)] if part.isdigit() else next(v for k, v in node.value if k.value == part)
    except (OSError, yaml.YAMLError, StopIteration, AttributeError, IndexError, TypeError):
        return f"config file {path}"
    return f"config file {path} at line {node.start_mark.line + 1}, column {node.start_mark.column + 1}"


@functools.cache
def _schema() -> dict[str, Any]:
    """config/schema.yaml, parsed once per process (read only: never modify the result)."""
    return yaml.load(SCHEMA.read_text(), Loader=_FAST_LOADER)


@functools.cache
def _packaged() -> dict[str, Any]:
    """The packaged config/config.yaml, parsed once per process (read only: never modify the result);
    ConfigError naming the file, line and column if it is not a YAML mapping."""
    try:
        data = yaml.load(DEFAULT_CONFIG.read_text(), Loader=_FAST_LOADER)
    except (OSError, yaml.YAMLError):
        data = None
    return data if isinstance(data, dict) else read_yaml(DEFAULT_CONFIG)


@functools.cache
def _packaged_optional() -> str:
    """The packaged default config without the schema's required keys, as JSON (cached, copied per use).

    Nor its `regions`: the other regions are a config's own choice (a config without the key has none,
    and a region's own config, which has none, does not get them back)."""
    required = {*_schema().get("required", []), "regions"}
    return json.dumps({k: v for k, v in _packaged().items() if k not in required})


def packaged_defaults() -> dict[str, Any]:
    """The packaged config/config.yaml's sections that the schema does not require (a fresh copy)."""
    return json.loads(_packaged_optional())


# ---------------------------------------------------------------------------------------------
# Plain data <-> the dataclasses
# ---------------------------------------------------------------------------------------------


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


@functools.cache
def _hints(tp: type) -> dict[str, Any]:
    return typing.get_type_hints(tp)


def _field_type(tp: Any, name: str, key: str) -> Any:
    """The type of key `name` of a `tp` (a config dataclass, or a mapping: any key); ConfigError naming
    `key` (its dotted path) if a `tp` has no such key."""
    if typing.get_origin(tp) is dict:
        return typing.get_args(tp)[1]
    hints = _hints(tp) if isinstance(tp, type) and dataclasses.is_dataclass(tp) else {}
    if name not in hints:
        raise ConfigError(f"config {key}: unknown key; allowed: {sorted(hints)}" if hints
                          else f"config {key}: no such key (its parent holds a value, not keys)")
    return hints[name]


# type -> (the Python types a plain value of it may have, what the error says is expected)
_SCALARS: dict[type, tuple[tuple[type, ...], str]] = {
    float: ((int, float), "a number"), int: ((int,), "an integer"), str: ((str,), "a string"),
    bool: ((bool,), "true or false")}


def _build(tp: Any, value: Any, where: str) -> Any:
    """Plain (YAML, JSON) data as the annotated type `tp`: nested dataclasses, tuples from lists, floats
    from integers, Literal choices; a value of the wrong type is a ConfigError naming its key path."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is dict or dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"config {where}: expected a mapping, got {value!r}")
        if origin is dict:
            return dict(value)
        kwargs = {k: _build(_field_type(tp, k, _join(where, k)), v, _join(where, k)) for k, v in value.items()}
        try:
            return tp(**kwargs)
        except TypeError as exc:
            raise ConfigError(f"config {where or 'root'}: {exc}") from None
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"config {where}: expected a list, got {value!r}")
        return tuple(_build(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is Literal:
        if value not in args:
            raise ConfigError(f"config {where}: {value!r} is not one of {args}")
        return value
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        return value if value is None or len(inner) != 1 else _build(inner[0], value, where)
    if tp in _SCALARS:
        kinds, expected = _SCALARS[tp]
        if not isinstance(value, kinds) or (isinstance(value, bool) and tp is not bool):
            raise ConfigError(f"config {where}: expected {expected}, got {value!r}")
        return float(value) if tp is float else value
    return value


def _to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [_to_plain(x) for x in obj]
    if isinstance(obj, Mapping):
        return {k: _to_plain(v) for k, v in obj.items()}
    return obj


def _assign(tp: type, data: dict[str, Any], key: str, value: Any, where: str) -> None:
    """Set the dotted `key` of `data`, the plain data of a `tp` at the key path `where`, to `value`
    (ConfigError naming the key if a `tp` has none such)."""
    parts = key.split(".")
    node, node_tp = data, tp
    for i, part in enumerate(parts):
        full = _join(where, ".".join(parts[: i + 1]))
        node_tp = _field_type(node_tp, part, full)
        if i == len(parts) - 1:
            node[part] = value
        elif isinstance(node.get(part), dict):
            node = node[part]
        else:
            raise ConfigError(f"config {_join(full, parts[i + 1])}: no such key ({full} holds a value, not keys)")


# ---------------------------------------------------------------------------------------------
# Roles of the keys, and the config dataclasses' one way to change a value
# ---------------------------------------------------------------------------------------------

# What a config key can be (True/False on its field, `role`, or its section, `section`); every list of
# keys is `keys_with` of one of them. Off unless said, but `hashed`.
ROLES: dict[str, str] = {
    "hashed": "some result depends on it (off: none does, bit for bit, so hashes leave it out: `NOT_HASHED`)",
    "model": "a trained model depends on it (`hab.agents.studies.model_keys`: the train rule, a checkpoint)",
    "resumable": "a model key that may change between a checkpoint and its resumption (how often it saves)",
    "study": "an Optuna study's trials depend on it (`hab.agents.studies.study_name`)",
    "episodes": "every policy's evaluation episodes depend on it (the workflow's `EVAL_KEYS`)",
    "learned": "the learned controllers read it, the other policies not (`registry.LEARNED_SIM_KEYS`)",
    "speed": "how fast or where it runs, never what: no model, study or episode depends on it",
}
_UNSET = object()


def _checked_roles(roles: Mapping[str, bool]) -> dict[str, bool]:
    unknown = sorted(set(roles) - set(ROLES))
    if unknown:
        raise TypeError(f"unknown config role(s) {unknown}; the roles are {list(ROLES)}")
    return dict(roles)


def role(*, default_factory: Callable[[], Any] | Any = dataclasses.MISSING, **roles: bool) -> Any:
    """A config field with these roles (`ROLES`) over its section's. Its default is the packaged
    config.yaml's (`section`); `default_factory` only for a key that file cannot hold."""
    return field(default_factory=default_factory, metadata={"roles": _checked_roles(roles)})


def _take_defaults(cls: type, path: str) -> None:
    """Give each field of `cls` the packaged config's value at the dotted `path` ("": the top level's
    `packaged_defaults`) as its default: none for the keys the schema requires there, and a key the file
    lacks keeps the code's default (it must have one)."""
    packaged: Any = _packaged() if path else packaged_defaults()
    schema = _schema()
    for part in filter(None, path.split(".")):
        packaged = packaged.get(part) if isinstance(packaged, dict) else None
        schema = schema.get("properties", {}).get(part, {})
    packaged, required = packaged if isinstance(packaged, dict) else {}, set(schema.get("required", ()))
    own = cls.__dict__["__annotations__"]
    inherited = getattr(cls, "__dataclass_fields__", {})
    for name, tp in _hints(cls).items():
        key = _join(path, name)
        attr = cls.__dict__.get(name, dataclasses.MISSING)
        if isinstance(attr, dataclasses.Field):
            coded = attr.default is not dataclasses.MISSING or attr.default_factory is not dataclasses.MISSING
        else:
            coded = attr is not dataclasses.MISSING
        if name in required:
            continue
        if name not in packaged:
            if not coded and name not in inherited:
                raise ConfigError(f"config file {DEFAULT_CONFIG} lacks {key}: each key the schema does not "
                                  "require has its default there")
            continue
        if coded:
            raise TypeError(f"{cls.__name__}.{name}: a default in the code and one in {DEFAULT_CONFIG}; keep one")
        try:
            default = _build(tp, packaged[name], key)
        except ConfigError as exc:
            raise ConfigError(f"{_located(DEFAULT_CONFIG, key)}: {str(exc).removeprefix('config ')}") from None
        if name not in own:  # inherited: declared again, with this default
            own[name] = inherited[name].type
            attr = field(metadata=inherited[name].metadata)
        elif not isinstance(attr, dataclasses.Field):
            attr = field()
        if isinstance(default, dict):
            attr.default_factory = functools.partial(copy.deepcopy, default)
        else:
            attr.default = default
        setattr(cls, name, attr)


def section(path: str | None = None, **roles: bool) -> Callable[[type], type]:
    """Make a class a frozen config dataclass whose defaults are the packaged config.yaml's values at the
    dotted key `path` ("": the top level; None: no defaults from the file) and whose keys have `roles`
    (`ROLES`) but where a field's own `role` says otherwise."""
    checked = _checked_roles(roles)

    def make(cls: type) -> type:
        if path is not None:
            _take_defaults(cls, path)
        out = dataclass(frozen=True)(cls)
        out.__roles__ = checked
        out.__config_path__ = path or ""
        return out

    return make


class Settings:
    """What every config dataclass does besides holding its values: `with_`."""

    __config_path__ = ""  # its key path in the config ("": the top level, or no fixed place)

    def with_(self, *changes: Any, validate: bool = False) -> Self:
        """A copy with changed values: dotted keys below this section, each followed by its value
        (`cfg.with_("train.torch_threads", 2, "sim.steps", 20)`), or nested mappings, merged as an overlay
        file is (mappings key by key, lists replaced: `cfg.with_({"sim": {"reward": "google"}})`).

        A value is converted and checked as a loaded one is (a list becomes a tuple, an integer a float
        where the field is one; a wrong type or an unknown key is a ConfigError naming its key), a whole
        `Config` by the cross-section rules (`check`); `validate` (a `Config` only) also checks it against
        config/schema.yaml, as for values read from a file."""
        where = type(self).__config_path__
        data = _to_plain(self)
        items = iter(changes)
        for change in items:
            if isinstance(change, Mapping):
                data = deep_merge(data, _to_plain(change))
            elif isinstance(change, str) and (value := next(items, _UNSET)) is not _UNSET:
                _assign(type(self), data, change, _to_plain(value), where)
            else:
                raise TypeError(f"with_ takes dotted keys, each followed by its value, or mappings; got {change!r}")
        if validate:
            if not isinstance(self, Config):
                raise TypeError("with_(validate=True) checks a whole Config against the schema, not a section")
            validate_dict(data)
        out = _build(type(self), data, where)
        if isinstance(out, Config):
            check(out)
        return out


# ---------------------------------------------------------------------------------------------
# The sections (each default: config/config.yaml's value of the key)
# ---------------------------------------------------------------------------------------------


@section("region", study=True)
class Region(Settings):
    """Bounds of the master forecast region (deg N, deg E in [-180, 180)), its name (a label of the
    region-transfer tables) and the offline source's climatology of it (`hab.sources.climates`)."""

    lat_min: float
    lat_max: float
    lon_min: float
    lon_max: float
    name: str
    climate: Literal["southwest", "equatorial"]


@section("era5")
class Era5Config(Settings):
    dataset: str
    pressure_levels_hpa: tuple[int, ...]
    grid_deg: float
    retries: int
    backoff_s: float
    # ERA5 files the user already holds (month YYYY-MM -> path): checked and used, not downloaded
    files: dict[str, str]


@section("soundings")
class SoundingsConfig(Settings):
    hours_utc: tuple[int, ...]
    request_delay_s: float
    retries: int
    backoff_s: float
    refetch_missing: bool
    # where real soundings come from: uwyo | iastate | igra2 (docs/soundings-services.md)
    service: Literal["uwyo", "iastate", "igra2"]
    # IGRA2 ids of stations (ICAO id -> e.g. USM00072274) where "USM000" + WMO is not the id
    igra2_ids: dict[str, str]


@section()
class Station(Settings):
    """A radiosonde site: ICAO id, WMO number, coordinates (deg) and elevation (m)."""

    id: str
    wmo: int
    name: str
    lat: float
    lon: float
    elevation_m: float = 0.0  # (the stations are a list: config.yaml holds no default of theirs)


@section("offline", study=True)
class OfflineConfig(Settings):
    """The offline observing-system simulation (docs/offline-source.md)."""

    missing_ascent_fraction: float
    burst_height_mean_m: float
    burst_height_sd_m: float
    anomaly_scale_ms: float
    era5_bias_ms: float
    n_modes: int
    era5_error_ms: float
    era5_vertical_cutoff_m: float
    era5_horizontal_cutoff_km: float
    sounding_noise_ms: float
    ascent_rate_ms: float
    sounding_quirk_rate: float  # share of offline ascents with one flaw of real archives
    station_missing_fraction: dict[str, float]


@section("winds", study=True)
class WindsConfig(Settings):
    altitude_min_m: float
    altitude_max_m: float
    bin_m: float
    grid_deg: float
    smoothing_sigma_km: float
    # the authors' smoothing: sigma in grid cells (overrides smoothing_sigma_km when set)
    smoothing_sigma_cells: float | None
    timewarp_hours: float
    # how the simulator reads both cubes between snapshots: linear, or the snapshot in effect
    time_interpolation: Literal["linear", "previous"] = role(model=True, episodes=True)


@section("score", study=True)
class ScoreConfig(Settings):
    n_bins: int = role(model=True, episodes=True)
    min_speed_ms: float = role(model=True, episodes=True)
    samples: int
    window_hours: float
    edge_km: float
    # a window's score: every snapshot in it (None), or lookups at these hours after its start
    lookup_hours: tuple[float, ...] | None = role(model=True, episodes=True)
    # Table 4's filter: each column on its own score > 0, or all three on the forecast's
    table_filter: Literal["each", "forecast"]


@section()
class Normal(Settings):
    """A normal distribution (m/s)."""

    mean: float
    sd: float


@section("sim", model=True, episodes=True, study=True)
class SimConfig(Settings):
    dt_s: float
    steps: int
    arena_km: float
    altitude_min_m: float
    altitude_max_m: float
    ascend_ms: Normal
    descend_ms: Normal
    stay_ms: Normal
    observe: Literal["forecast", "synthetic"]
    # the observation: the paper's Table 2, or those plus, for each of the last history_steps
    # decisions, its action and the measured ground velocity and altitude at its end
    observation: Literal["paper", "history"] = role(learned=True)
    history_steps: int = role(learned=True)
    # the controller decides every this many steps and holds its action in between (1: every step)
    control_interval_steps: int = role(learned=True)
    reward: Literal["piecewise", "google", "euclidean"]
    c_cliff: float
    tau_km: float
    cliff_base: float
    radius_km: float
    inner_radius_km: float
    # the episode's time limit: a truncation (learners bootstrap past it) or a termination
    time_limit: Literal["truncate", "terminate"]
    # numba threads of the vector envs' step kernel (1: the serial kernel, leaving cores to the learner)
    threads: int = role(speed=True, hashed=False)


@section("train", model=True, study=True)
class TrainConfig(Settings):
    # training seeds per month: one model each, all evaluated on the same episodes (how many, not what)
    seeds: int = role(model=False, study=False)
    # the learner: stable-baselines3's DQN or sb3-contrib's QR-DQN (distributional)
    algorithm: Literal["dqn", "qrdqn"]
    total_timesteps: int
    n_envs: int
    score_threshold: float
    checkpoint_every_steps: int = role(resumable=True)
    device: str = role(speed=True)
    torch_threads: int = role(speed=True)
    # the DQN gradient step: one compiled kernel (numba, BLAS) or torch's kernels (SB3's arithmetic)
    update: Literal["kernel", "torch"]
    curve_every_steps: int = role(resumable=True)
    curve_window_episodes: int
    pool_candidates: int
    curriculum_final_threshold: float | None
    curriculum_fraction: float
    # best-model selection: score at each checkpoint and the end on validation episodes, keep the best
    select_best: bool
    validation_episodes: int
    # the forecast planner (eval.forecast_planner) as a teacher: this many of its decisions written into
    # the replay buffer before RL (0: none); and its advice as an observation feature of the DQN
    teacher_decisions: int
    planner_advice: bool
    # stable-baselines3 DQN keyword arguments (net_arch goes into policy_kwargs).
    dqn: dict[str, Any]


@section("tune", study=True)
class TuneConfig(Settings):
    storage: str = role(study=False)  # where the study lives
    trials: int = role(study=False)  # how many trials, not what one is
    timesteps_per_trial: int
    validation_episodes: int
    reports_per_trial: int
    startup_trials: int


@section("eval.oracle")
class OracleConfig(Settings):
    """The receding-horizon oracle: K target altitudes simulated H steps ahead, replanned every R."""

    candidates: int
    horizon_steps: int
    replan_steps: int
    terminal_weight_per_km: float
    tolerance_m: float
    plan_dt_s: float
    # altitude segments of a plan: 1 = one target for the whole horizon; S > 1 = a target for each
    # of S equal parts of it, searched by beam search keeping the `beam` best plans per balloon
    # (the one-target plans compete too, so more segments never plan worse)
    segments: int
    beam: int


@section("eval.forecast_planner")
class ForecastPlannerConfig(OracleConfig):
    """The oracle's search planned on what the DQN observes (`hab.agents.planner`): the forecast,
    corrected by the winds the balloon measured. The measured-minus-forecast wind at each measured
    altitude is added to the forecast at altitudes within about `measured_decay_m` of it (weight
    exp(-|dz| / measured_decay_m); 0: none) for about `measured_decay_s` of the look-ahead
    (weight exp(-dt / measured_decay_s); 0: none; the default 1e9 s: no decay over a look-ahead of
    hours). Its own defaults (converged on validation episodes, docs/evaluation.md): K = 18, a
    150 s look-ahead step, replanning every 15 steps. It decides when the DQN does, every
    `sim.control_interval_steps` steps (`every_step`: at every simulator step, the oracle's way)."""

    measured_decay_m: float
    measured_decay_s: float
    every_step: bool


@section("eval")
class EvalConfig(Settings):
    episodes: int = role(episodes=True)
    # the episodes that count (the paper's Table 5): forecast score above this
    score_threshold: float = role(episodes=True)
    # also fly the drawn episodes that do not count (the all-episode columns of the tables)
    all_episodes: bool = role(episodes=True)
    # the DQN's evaluation actions: greedy (0) or epsilon-greedy with this epsilon
    dqn_epsilon: float
    policies: tuple[str, ...]
    # years whose same calendar month each month's models and the baselines also fly (new weather:
    # on the offline source the nature run of that month, on real data that year's data)
    other_years: tuple[int, ...]
    batch_size: int = role(episodes=True)
    greedy_tolerance_m: float
    oracle: OracleConfig
    forecast_planner: ForecastPlannerConfig
    trajectories: int
    heatmap_bins: int
    heatmap_min_count: int


@section("experiments")
class ExperimentsConfig(Settings):
    """The paper's other findings (hab.experiments.stages): budgets of the variant runs."""

    # training seeds of each variant (the first ones of train.seeds; null: all of train.seeds)
    seeds: int | None
    # rewards trained beside the main pipeline's sim.reward (piecewise)
    rewards: tuple[str, ...]
    # forecast-score bin edges of the perfect-forecast table
    score_bins: tuple[float, ...]
    # the importance study per month: random-search trials of tuning_timesteps env steps each
    tuning_trials: int
    tuning_timesteps: int


@section("real")
class RealConfig(Settings):
    """Folders of real data that the real-data targets read (docs/real-data.md); never downloaded."""

    # UWyo TEXT:LIST month pages, plain or gzipped, any station and months
    soundings_dir: str
    # RadioWinds direction tables STATION-YYYY-radiosonde.csv and STATION-YYYY-era5.csv
    radiowinds_dir: str


@section("real_winds")
class RealWindsConfig(Settings):
    """Station keeping on real winds (hab.experiments.real_winds, docs/real-winds.md): the observed
    forecast where no ERA5 exists, and which years are flown out of sample."""

    # synthetic: the truth at the forecast levels; persistence: the previous ascent, 12 h old
    forecast: Literal["synthetic", "persistence"]
    # the years flown out of sample; each calendar month's models train on its other years
    test_years: tuple[int, ...]
    # fewest days with a usable ascent a month needs
    min_ascent_days: int


@section("")
class Config(Settings):
    """The whole pipeline configuration (see config/README.md)."""

    source: Literal["offline", "real"] = role(model=True, study=True)
    seed: int = role(model=True, episodes=True, study=True)
    months: tuple[str, ...]
    region: Region
    era5: Era5Config
    soundings: SoundingsConfig
    stations: tuple[Station, ...] = role(study=True)
    offline: OfflineConfig
    winds: WindsConfig
    score: ScoreConfig
    sim: SimConfig
    train: TrainConfig
    tune: TuneConfig
    eval: EvalConfig
    experiments: ExperimentsConfig
    real: RealConfig
    real_winds: RealWindsConfig
    # other regions (name -> overlay of the sections that differ), each with its own pipeline; none
    # unless a config lists them (config.yaml's are the home config's, not every config's)
    regions: dict[str, dict[str, Any]] = role(hashed=False, default_factory=dict)

    def for_region(self, name: str) -> Config:
        """The config of the other region `name`: this one with the region's overlay merged over it
        (ConfigError naming `regions.<name>` if the merged config is invalid)."""
        try:
            return from_dict(region_config_dict(self.to_dict(), name))
        except ConfigError as exc:
            raise ConfigError(f"config regions.{name} (merged over the home config): {exc}") from None

    def station(self, station_id: str) -> Station:
        """The configured station with this ICAO id (ConfigError if unknown)."""
        for s in self.stations:
            if s.id == station_id:
                return s
        raise ConfigError(f"station {station_id!r} is not in the config's stations")

    def to_dict(self) -> dict[str, Any]:
        """The config as plain JSON-compatible data."""
        return _to_plain(self)

    def values(self, *keys: str) -> dict[str, Any]:
        """The values of `keys` (sections or dotted keys, e.g. "eval.oracle"; all sections when
        none), without the `NOT_HASHED` settings (how fast, not what: no result depends on them)."""
        data = self.to_dict()
        for key in NOT_HASHED:
            *parents, last = key.split(".")
            node = data
            for part in parents:
                node = node.get(part, {})
            node.pop(last, None)
        out: dict[str, Any] = {}
        for key in keys:
            if key in NOT_HASHED:
                continue
            node = data
            for part in key.split("."):
                node = node[part]
            out[key] = node
        return out if keys else data

    def hash(self, *sections: str) -> str:
        """A short stable hash of the named sections or keys (all when none), for provenance attrs."""
        blob = json.dumps(self.values(*sections), sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


def _implied(roles: dict[str, bool]) -> dict[str, bool]:
    """`roles` with what they imply: a speed key is nothing else; a learned key no episode key."""
    out = dict(roles)
    if out["speed"]:
        out.update(model=False, study=False, episodes=False)
    if out["learned"]:
        out["episodes"] = False
    return out


def _keys_with(cls: type, prefix: str, above: dict[str, bool], name: str, value: bool) -> tuple[list[str], bool]:
    """(`keys_with` below the section `cls` at `prefix`, whether every hashed key of it qualifies)."""
    keys: list[str] = []
    whole = True
    for f in dataclasses.fields(cls):
        key, tp = prefix + f.name, _hints(cls)[f.name]
        roles = {**above, **cls.__roles__, **f.metadata.get("roles", {})}
        if dataclasses.is_dataclass(tp):
            sub, sub_whole = _keys_with(tp, key + ".", roles, name, value)
            keys += [key] if sub and sub_whole else sub
            whole = whole and sub_whole
            continue
        roles = _implied(roles)
        if name != "hashed" and not roles["hashed"]:
            continue
        if roles[name] == value:
            keys.append(key)
        else:
            whole = False
    return keys, whole


@functools.cache
def keys_with(name: str, value: bool = True) -> tuple[str, ...]:
    """The config keys whose role `name` (`ROLES`) is `value`, in the form `Config.values` takes: a
    section by its name where all its keys qualify, else its qualifying keys (dotted). An unhashed key is
    in no list but `keys_with("hashed", False)`: `Config.values`, which the lists feed, leaves it out."""
    if name not in ROLES:
        raise ValueError(f"unknown config role {name!r}; the roles are {list(ROLES)}")
    defaults = {r: r == "hashed" for r in ROLES}
    return tuple(_keys_with(Config, "", defaults, name, value)[0])


# Keys that never change a stage's results (how fast it runs; the other regions, which have their own
# pipelines); provenance hashes leave them out.
NOT_HASHED = keys_with("hashed", False)


def deep_merge(base: dict[str, Any], overlay: dict[str, Any]) -> dict[str, Any]:
    """`overlay` on top of `base`, nested mappings merged key by key (as Snakemake does)."""
    out = dict(base)
    for k, v in overlay.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def region_config_dict(data: dict[str, Any], name: str) -> dict[str, Any]:
    """The plain config of the other region `name` of `data["regions"]`: its overlay merged over `data`
    (lists such as the stations replaced), `region.name` set to `name`, and no other regions of its own."""
    regions = data.get("regions") or {}
    if name not in regions:
        raise ConfigError(f"config regions: no region {name!r}; the config has {sorted(regions)}")
    out = deep_merge(data, regions[name])
    out["region"] = {**out["region"], "name": name}
    out["regions"] = {}
    return out


def validate_dict(data: dict[str, Any]) -> None:
    """Validate plain config data against config/schema.yaml (ConfigError naming the key)."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(_schema())
    errors = sorted(validator.iter_errors(data), key=lambda e: list(e.absolute_path))
    if errors:
        err = errors[0]
        key = ".".join(str(p) for p in err.absolute_path) or "(root)"
        hint = err.schema.get("description") if isinstance(err.schema, dict) else None
        raise ConfigError(f"config {key}: {err.message}" + (f" (expected {hint})" if hint and err.validator == "pattern" else ""))


def from_dict(data: dict[str, Any], validate: bool = True) -> Config:
    """Build the typed Config from plain (e.g. Snakemake's) config data.

    Keys the schema does not require and `data` lacks come from the packaged config/config.yaml
    (`packaged_defaults`), so the library and the pipeline share one set of defaults (e.g. train.dqn).
    """
    data = deep_merge(packaged_defaults(), data)
    if validate:
        validate_dict(data)
    cfg = _build(Config, data, "")
    check(cfg)
    return cfg


def check(cfg: Config) -> None:
    """Consistency checks that a JSON schema cannot express."""
    from hab.core.months import parse_month

    for m in cfg.months:
        parse_month(m)
    r = cfg.region
    if not (r.lat_min < r.lat_max and r.lon_min < r.lon_max):
        raise ConfigError(f"config region: empty bounds {r}")
    ids = [s.id for s in cfg.stations]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"config stations: duplicated ids {sorted({i for i in ids if ids.count(i) > 1})}")
    w = cfg.winds
    if w.altitude_max_m <= w.altitude_min_m:
        raise ConfigError("config winds: altitude_max_m must be above altitude_min_m")
    s = cfg.sim
    if s.altitude_max_m <= s.altitude_min_m:
        raise ConfigError("config sim: altitude_max_m must be above altitude_min_m")
    if not s.inner_radius_km < s.radius_km:
        raise ConfigError(f"config sim.inner_radius_km: {s.inner_radius_km:g} km must be below sim.radius_km "
                          f"({s.radius_km:g} km): the inner circle lies inside the station circle")
    # (each region's merged config is validated where it is built, `Config.for_region`: the workflow
    # builds them once at its start, and every job's config load does not pay for them again)
    for name in cfg.regions:
        if name == cfg.region.name:
            raise ConfigError(f"config regions.{name}: the name is the home region's (region.name); rename one")
    if not cfg.eval.policies:
        raise ConfigError("config eval.policies: empty; list at least one of dqn, stay, random, greedy, oracle")
    check_device(cfg.train.device, "config train.device")
    if cfg.train.total_timesteps < 1:
        raise ConfigError(f"config train.total_timesteps: {cfg.train.total_timesteps} must be at least 1 env step")


DEVICE_PATTERN = re.compile(r"^(cpu|cuda|auto|cuda:[0-9]+)$")


def check_device(device: str, what: str = "train.device") -> str:
    """`device` if it is cpu, cuda, auto or cuda:N (torch device names); ConfigError naming `what` if not."""
    if not isinstance(device, str) or not DEVICE_PATTERN.match(device):
        raise ConfigError(f"{what}: {device!r} is not a device; use cpu, cuda, auto (GPU when present) "
                          "or cuda:N (the N-th GPU)")
    return device


def load_config(*paths: str | Path, overrides: dict[str, Any] | None = None) -> Config:
    """Load and validate YAML config files, later ones merged over earlier ones.

    With no path, the repository's `config/config.yaml` is used.
    """
    files = [Path(p) for p in paths] or [DEFAULT_CONFIG]
    data: dict[str, Any] = {}
    for p in files:
        data = deep_merge(data, read_yaml(p))
    if overrides:
        data = deep_merge(data, overrides)
    required = _schema().get("required", [])
    absent = [k for k in required if k not in data]
    if absent and files[0].resolve() != DEFAULT_CONFIG.resolve():
        names = ", ".join(str(p) for p in files)
        raise ConfigError(
            f"config {names}: lacks the required key(s) {absent}: {files[0]} looks like an overlay. Overlays merge "
            f"over the base config/config.yaml: give the base first (hab ... --config config/config.yaml "
            f"--config {files[0]}); Snakemake's --configfile {files[0]} merges over the base by itself")
    return from_dict(data)
