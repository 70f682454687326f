"""The typed configuration of the pipeline, loaded once and passed down.

`config/config.yaml` is validated against `config/schema.yaml` (Snakemake does this at start
with `snakemake.utils.validate`; `load_config` does the same for library and CLI users), then
turned into the frozen dataclasses below. Nothing here is global or mutable: every stage takes
the `Config` (or the one section it needs) as an argument.

Units are in the field names: `_m` metres, `_km` kilometres, `_ms` m/s, `_s` seconds,
`_hpa` hectopascal, `_deg` degrees.

Why one module of ~550 lines: most of it is the frozen dataclass of each config section, one
screen each, kept together so that they can be read against `config/schema.yaml` in one place;
the loader, merge and cross-section checks that build them are the rest.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.resources
import json
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from hab.core.errors import ConfigError

REPO_ROOT = Path(__file__).resolve().parents[3]
# Shipped as package data (src/hab/data/*.yaml link to config/*.yaml, which setuptools copies into
# the wheel), so an installed hab finds the same defaults and schema as the Snakemake workflow.
DEFAULT_CONFIG = Path(str(importlib.resources.files("hab") / "data" / "config.yaml"))
SCHEMA = Path(str(importlib.resources.files("hab") / "data" / "schema.yaml"))


# Keys that never change a stage's results (how fast it runs; the other regions, which have their own
# pipelines); provenance hashes leave them out.
NOT_HASHED = (("sim", "threads"), ("regions",))


@dataclass(frozen=True)
class Region:
    """Bounds of the master forecast region (deg N, deg E in [-180, 180)), its name (a label of the
    region-transfer tables) and the offline source's climatology of it (`hab.sources.climates`)."""

    lat_min: float
    lat_max: float
    lon_min: float
    lon_max: float
    name: str = "southwest"
    climate: Literal["southwest", "equatorial"] = "southwest"


@dataclass(frozen=True)
class Era5Config:
    dataset: str = "reanalysis-era5-pressure-levels"
    pressure_levels_hpa: tuple[int, ...] = (20, 30, 50, 70, 100, 125, 150)
    grid_deg: float = 0.25
    retries: int = 5
    backoff_s: float = 30.0
    # ERA5 files the user already holds (month YYYY-MM -> path): checked and used, not downloaded
    files: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class SoundingsConfig:
    hours_utc: tuple[int, ...] = (0, 12)
    request_delay_s: float = 2.0
    retries: int = 4
    backoff_s: float = 10.0
    refetch_missing: bool = False
    # where real soundings come from: uwyo | iastate | igra2 (docs/soundings-services.md)
    service: Literal["uwyo", "iastate", "igra2"] = "uwyo"
    # IGRA2 ids of stations (ICAO id -> e.g. USM00072274) where "USM000" + WMO is not the id
    igra2_ids: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Station:
    """A radiosonde site: ICAO id, WMO number, coordinates (deg) and elevation (m)."""

    id: str
    wmo: int
    name: str
    lat: float
    lon: float
    elevation_m: float = 0.0


@dataclass(frozen=True)
class OfflineConfig:
    """The offline observing-system simulation (docs/offline-source.md)."""

    missing_ascent_fraction: float = 0.04
    burst_height_mean_m: float = 28500.0
    burst_height_sd_m: float = 3000.0
    anomaly_scale_ms: float = 4.0
    era5_bias_ms: float = 0.5
    n_modes: int = 64
    era5_error_ms: float = 3.5
    era5_vertical_cutoff_m: float = 6000.0
    era5_horizontal_cutoff_km: float = 500.0
    sounding_noise_ms: float = 0.7
    ascent_rate_ms: float = 5.0
    sounding_quirk_rate: float = 0.03  # share of offline ascents with one flaw of real archives
    station_missing_fraction: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class WindsConfig:
    altitude_min_m: float = 15000.0
    altitude_max_m: float = 26250.0
    bin_m: float = 250.0
    grid_deg: float = 0.25
    smoothing_sigma_km: float = 60.0
    # the authors' smoothing: sigma in grid cells (overrides smoothing_sigma_km when set)
    smoothing_sigma_cells: float | None = None
    timewarp_hours: float = 3.0
    # how the simulator reads both cubes between snapshots: linear, or the snapshot in effect
    time_interpolation: Literal["linear", "previous"] = "linear"


@dataclass(frozen=True)
class ScoreConfig:
    n_bins: int = 8
    min_speed_ms: float = 0.0
    samples: int = 10000
    window_hours: float = 20.0
    edge_km: float = 75.0
    # a window's score: every snapshot in it (None), or lookups at these hours after its start
    lookup_hours: tuple[float, ...] | None = None
    # Table 4's filter: each column on its own score > 0, or all three on the forecast's
    table_filter: Literal["each", "forecast"] = "each"


@dataclass(frozen=True)
class Normal:
    """A normal distribution (m/s)."""

    mean: float
    sd: float


@dataclass(frozen=True)
class SimConfig:
    dt_s: float = 60.0
    steps: int = 1200
    arena_km: float = 150.0
    altitude_min_m: float = 15000.0
    altitude_max_m: float = 25000.0
    ascend_ms: Normal = Normal(1.80, 0.14)
    descend_ms: Normal = Normal(2.80, 0.30)
    stay_ms: Normal = Normal(0.00, 1.25)
    observe: Literal["forecast", "synthetic"] = "forecast"
    # the observation: the paper's Table 2, or those plus, for each of the last history_steps
    # decisions, its action and the measured ground velocity and altitude at its end
    observation: Literal["paper", "history"] = "history"
    history_steps: int = 4
    # the controller decides every this many steps and holds its action in between (1: every step)
    control_interval_steps: int = 10
    reward: Literal["piecewise", "google", "euclidean"] = "piecewise"
    c_cliff: float = 0.4
    tau_km: float = 100.0
    cliff_base: float = 2.0
    radius_km: float = 50.0
    inner_radius_km: float = 25.0
    # the episode's time limit: a truncation (learners bootstrap past it) or a termination
    time_limit: Literal["truncate", "terminate"] = "truncate"
    # numba threads of the vector envs' step kernel (1: the serial kernel, leaving cores to the learner)
    threads: int = 1


@dataclass(frozen=True)
class TrainConfig:
    # training seeds per month: one model each, all evaluated on the same episodes
    seeds: int = 3
    # the learner: stable-baselines3's DQN or sb3-contrib's QR-DQN (distributional)
    algorithm: Literal["dqn", "qrdqn"] = "dqn"
    total_timesteps: int = 1_250_000
    n_envs: int = 64
    score_threshold: float = 0.0
    checkpoint_every_steps: int = 250_000
    device: str = "cpu"
    torch_threads: int = 1
    # the DQN gradient step: one compiled kernel (numba, BLAS) or torch's kernels (SB3's arithmetic)
    update: Literal["kernel", "torch"] = "kernel"
    curve_every_steps: int = 25_000
    curve_window_episodes: int = 256
    pool_candidates: int = 4096
    curriculum_final_threshold: float | None = None
    curriculum_fraction: float = 0.5
    # best-model selection: score at each checkpoint and the end on validation episodes, keep the best
    select_best: bool = True
    validation_episodes: int = 128
    # stable-baselines3 DQN keyword arguments (net_arch goes into policy_kwargs).
    dqn: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TuneConfig:
    storage: str = "sqlite:///results/tuning/optuna.db"
    trials: int = 20
    timesteps_per_trial: int = 300_000
    validation_episodes: int = 128
    reports_per_trial: int = 3
    startup_trials: int = 4


@dataclass(frozen=True)
class OracleConfig:
    """The receding-horizon oracle: K target altitudes simulated H steps ahead, replanned every R."""

    candidates: int = 9
    horizon_steps: int = 120
    replan_steps: int = 30
    terminal_weight_per_km: float = 0.02
    tolerance_m: float = 150.0
    plan_dt_s: float = 300.0
    # altitude segments of a plan: 1 = one target for the whole horizon; S > 1 = a target for each
    # of S equal parts of it, searched by beam search keeping the `beam` best plans per balloon
    # (the one-target plans compete too, so more segments never plan worse)
    segments: int = 1
    beam: int = 4


@dataclass(frozen=True)
class ForecastPlannerConfig(OracleConfig):
    """The oracle's search planned on what the DQN observes (`hab.agents.planner`): the forecast,
    corrected by the winds the balloon measured. The measured-minus-forecast wind at each measured
    altitude is added to the forecast at altitudes within about `measured_decay_m` of it (weight
    exp(-|dz| / measured_decay_m); 0: none) for about `measured_decay_s` of the look-ahead
    (weight exp(-dt / measured_decay_s); 0: none; the default 1e9 s: no decay over a look-ahead of
    hours). Its own defaults (converged on validation episodes, docs/evaluation.md): K = 18, a
    150 s look-ahead step, replanning every 15 steps."""

    candidates: int = 18
    replan_steps: int = 15
    plan_dt_s: float = 150.0
    measured_decay_m: float = 1000.0
    measured_decay_s: float = 1.0e9


@dataclass(frozen=True)
class EvalConfig:
    episodes: int = 512
    # the episodes that count (the paper's Table 5): forecast score above this
    score_threshold: float = 0.0
    # also fly the drawn episodes that do not count (the all-episode columns of the tables)
    all_episodes: bool = True
    # the DQN's evaluation actions: greedy (0) or epsilon-greedy with this epsilon
    dqn_epsilon: float = 0.0
    policies: tuple[str, ...] = ("dqn", "dqn_ensemble", "stay", "random", "greedy", "oracle", "forecast_planner")
    # years whose same calendar month each month's models and the baselines also fly (new weather:
    # on the offline source the nature run of that month, on real data that year's data)
    other_years: tuple[int, ...] = (2022, 2024)
    batch_size: int = 512
    greedy_tolerance_m: float = 150.0
    oracle: OracleConfig = OracleConfig()
    forecast_planner: ForecastPlannerConfig = ForecastPlannerConfig()
    trajectories: int = 4
    heatmap_bins: int = 10
    heatmap_min_count: int = 5


@dataclass(frozen=True)
class ExperimentsConfig:
    """The paper's other findings (hab.experiments.stages): budgets of the variant runs."""

    # training seeds of each variant (the first ones of train.seeds; null: all of train.seeds)
    seeds: int | None = 1
    # rewards trained beside the main pipeline's sim.reward (piecewise)
    rewards: tuple[str, ...] = ("google", "euclidean")
    # forecast-score bin edges of the perfect-forecast table
    score_bins: tuple[float, ...] = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
    # the importance study per month: random-search trials of tuning_timesteps env steps each
    tuning_trials: int = 8
    tuning_timesteps: int = 100_000


@dataclass(frozen=True)
class RealConfig:
    """Folders of real data that the real-data targets read (docs/real-data.md); never downloaded."""

    # UWyo TEXT:LIST month pages, plain or gzipped, any station and months
    soundings_dir: str = "resources/real/tucson"
    # RadioWinds direction tables STATION-YYYY-radiosonde.csv and STATION-YYYY-era5.csv
    radiowinds_dir: str = "resources/real/radiowinds"


@dataclass(frozen=True)
class RealWindsConfig:
    """Station keeping on real winds (hab.experiments.real_winds, docs/real-winds.md): the observed
    forecast where no ERA5 exists, and which years are flown out of sample."""

    # synthetic: the truth at the forecast levels; persistence: the previous ascent, 12 h old
    forecast: Literal["synthetic", "persistence"] = "persistence"
    # the years flown out of sample; each calendar month's models train on its other years
    test_years: tuple[int, ...] = (2019,)
    # fewest days with a usable ascent a month needs
    min_ascent_days: int = 2


@dataclass(frozen=True)
class Config:
    """The whole pipeline configuration (see config/README.md)."""

    source: Literal["offline", "real"]
    seed: int
    months: tuple[str, ...]
    region: Region
    era5: Era5Config
    soundings: SoundingsConfig
    stations: tuple[Station, ...]
    offline: OfflineConfig = OfflineConfig()
    winds: WindsConfig = WindsConfig()
    score: ScoreConfig = ScoreConfig()
    sim: SimConfig = SimConfig()
    train: TrainConfig = TrainConfig()
    tune: TuneConfig = TuneConfig()
    eval: EvalConfig = EvalConfig()
    experiments: ExperimentsConfig = ExperimentsConfig()
    real: RealConfig = RealConfig()
    real_winds: RealWindsConfig = RealWindsConfig()
    # other regions (name -> overlay of the sections that differ), each with its own pipeline
    regions: dict[str, dict[str, Any]] = field(default_factory=dict)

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
        for path in NOT_HASHED:
            node = data
            for part in path[:-1]:
                node = node.get(part, {})
            node.pop(path[-1], None)
        if not keys:
            return data
        out: dict[str, Any] = {}
        for key in keys:
            if tuple(key.split(".")) in NOT_HASHED:
                continue
            node = data
            for part in key.split("."):
                node = node[part]
            out[key] = node
        return out

    def hash(self, *sections: str) -> str:
        """A short stable hash of the named sections or keys (all when none), for provenance attrs."""
        blob = json.dumps(self.values(*sections), sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


def _to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [_to_plain(x) for x in obj]
    if isinstance(obj, dict):
        return {k: _to_plain(v) for k, v in obj.items()}
    return obj


def _build(tp: Any, value: Any, where: str) -> Any:
    """Turn plain YAML data into the annotated type `tp`; errors name the key path."""
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"config {where}: expected a mapping, got {value!r}")
        hints = typing.get_type_hints(tp)
        names = {f.name for f in dataclasses.fields(tp)}
        unknown = sorted(set(value) - names)
        if unknown:
            raise ConfigError(f"config {where}: unknown key(s) {unknown}; allowed: {sorted(names)}")
        kwargs = {k: _build(hints[k], v, f"{where}.{k}" if where else k) for k, v in value.items()}
        try:
            return tp(**kwargs)
        except TypeError as exc:
            raise ConfigError(f"config {where or 'root'}: {exc}") from None
    if origin is tuple:
        (inner, *_rest) = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"config {where}: expected a list, got {value!r}")
        return tuple(_build(inner, v, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"config {where}: expected a mapping, got {value!r}")
        return dict(value)
    if origin is Literal:
        if value not in typing.get_args(tp):
            raise ConfigError(f"config {where}: {value!r} is not one of {typing.get_args(tp)}")
        return value
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None or len(args) != 1:
            return value
        return _build(args[0], value, where)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"config {where}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config {where}: expected an integer, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"config {where}: expected a string, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config {where}: expected true or false, got {value!r}")
        return value
    return value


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


# The packaged schema and defaults are parsed with libyaml's safe loader where PyYAML has it (the
# same documents, about ten times faster than the pure-Python one: every pipeline job builds a
# config); a user's files keep the pure-Python loader, whose errors name the line and column.
_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@functools.cache
def _schema() -> dict[str, Any]:
    """config/schema.yaml, parsed once per process (read only: never modify the result)."""
    return yaml.load(SCHEMA.read_text(), Loader=_FAST_LOADER)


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


@functools.cache
def _packaged_optional() -> str:
    """The packaged default config without the schema's required keys, as JSON (cached, copied per use).

    Nor its `regions`: the other regions are a config's own choice (a config without the key has none,
    and a region's own config, which has none, does not get them back)."""
    required = {*_schema().get("required", []), "regions"}
    data = yaml.load(DEFAULT_CONFIG.read_text(), Loader=_FAST_LOADER)
    return json.dumps({k: v for k, v in data.items() if k not in required})


def packaged_defaults() -> dict[str, Any]:
    """The packaged config/config.yaml's sections that the schema does not require (a fresh copy)."""
    return json.loads(_packaged_optional())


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
