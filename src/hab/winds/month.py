"""A month's two wind cubes, loaded once: the fast readers the simulator flies in and the
datasets the forecast score reads."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import xarray as xr

from hab.winds.cube import open_cube
from hab.winds.lookup import ForecastWinds, SyntheticWinds, set_time_interpolation


@dataclass
class MonthData:
    """A month's cubes, loaded once: fast readers for the simulator, datasets for the score."""

    month: str
    synthetic: SyntheticWinds
    forecast: ForecastWinds
    synthetic_ds: xr.Dataset
    forecast_ds: xr.Dataset

    @classmethod
    def load(
        cls, month: str, synthetic_path: str | Path, forecast_path: str | Path, time_interpolation: str = "linear"
    ) -> MonthData:
        """Read both cubes of `month` (FileNotFoundError / CubeLayoutError naming the file); the
        simulator reads them in time as `time_interpolation` says (`winds.time_interpolation`)."""
        syn_ds = open_cube(synthetic_path, kind="synthetic")
        fc_ds = open_cube(forecast_path, kind="forecast")
        syn = SyntheticWinds.from_dataset(syn_ds, source=str(synthetic_path))
        fc = ForecastWinds.from_dataset(fc_ds, source=str(forecast_path))
        for w in (syn, fc):
            set_time_interpolation(w, time_interpolation)
        return cls(month, syn, fc, syn_ds, fc_ds)
