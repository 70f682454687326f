"""Finding the config and a month's cubes for the env, the VecEnv and the CLI."""

from __future__ import annotations

from pathlib import Path

from hab.core.config import Config, ConfigError, load_config
from hab.core.months import parse_month
from hab.winds.lookup import ForecastWinds, SyntheticWinds, set_time_interpolation

ConfigArg = Config | str | Path | None


def resolve_config(config: ConfigArg) -> Config:
    """A `Config` from a Config, a YAML path, or None (the repository's config/config.yaml)."""
    if isinstance(config, Config):
        return config
    if config is None:
        return load_config()
    if isinstance(config, (str, Path)):
        return load_config(config)
    raise ConfigError(f"config must be a hab Config, a YAML path or None, got {type(config).__name__}")


def resolve_month(month: str | None, cfg: Config) -> str:
    """`month` checked as YYYY-MM, or the config's first month when None."""
    if month is None:
        if not cfg.months:
            raise ConfigError("config months is empty: pass month=YYYY-MM")
        month = cfg.months[0]
    parse_month(month)
    return month


def cube_paths(month: str, results_dir: str | Path) -> tuple[Path, Path]:
    """Paths of the month's synthetic and forecast cubes (docs/formats.md)."""
    root = Path(results_dir)
    return root / "winds" / "synthetic" / f"{month}.zarr", root / "winds" / "forecast" / f"{month}.zarr"


def load_winds(month: str, cfg: Config | None = None, results_dir: str | Path = "results") -> tuple[SyntheticWinds, ForecastWinds]:
    """The month's synthetic and forecast cubes, loaded into memory.

    A missing cube is a FileNotFoundError naming it; with `cfg`, a forecast whose levels are not
    the configured `era5.pressure_levels_hpa` is a ValueError (the observation's size depends on them).
    """
    syn_path, fc_path = cube_paths(month, results_dir)
    syn, fc = SyntheticWinds.from_zarr(syn_path), ForecastWinds.from_zarr(fc_path)
    if cfg is not None and sorted(fc.level_hpa.tolist()) != sorted(float(x) for x in cfg.era5.pressure_levels_hpa):
        raise ValueError(f"{fc_path}: levels {fc.level_hpa.tolist()} hPa differ from the config's "
                         f"era5.pressure_levels_hpa {list(cfg.era5.pressure_levels_hpa)}")
    if cfg is not None:
        for w in (syn, fc):
            set_time_interpolation(w, cfg.winds.time_interpolation)
    return syn, fc
