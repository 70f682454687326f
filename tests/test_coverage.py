"""Coverage of a month by an ERA5 file: missing days and hours, region sides, grid spacing, in words."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.core.config import ConfigError, Region, load_config
from hab.core.months import month_times
from hab.sources import coverage

REGION = Region(lat_min=30.0, lat_max=45.0, lon_min=-125.0, lon_max=-100.0)


def test_missing_times_are_whole_days_as_ranges_and_single_hours():
    want = month_times("2023-02", (0, 12))
    have = [t for t in want if t.day not in (1, 2, 3, 9, 28) and t != pd.Timestamp("2023-02-14 12:00")]
    assert coverage.time_gaps(np.array(have, dtype="datetime64[ns]"), want) == [
        "5 of 28 days: 2023-02-01..03, 2023-02-09, 2023-02-28", "2023-02-14 at 12Z"]
    assert coverage.time_gaps(want.to_numpy(), want) == []


def test_region_sides_and_grid_spacing():
    lat = np.arange(30.0, 45.01, 0.25)
    lon = np.arange(-125.0, -99.99, 0.25)
    assert coverage.region_gaps(lat, lon, REGION, 0.25) == []
    assert coverage.region_gaps(lat[4:-2], lon, REGION, 0.25) == [
        "north of 44.5 N (region to 45 N)", "south of 31 N (region from 30 N)"]
    assert coverage.region_gaps(lat[::2], lon, REGION, 0.25) == ["latitude spacing 0.5 deg, not era5.grid_deg 0.25"]


def test_era5_files_keys_are_months():
    with pytest.raises(ConfigError, match="era5"):
        load_config(overrides={"era5": {"files": {"2023-7": "x.nc"}}})
    assert load_config(overrides={"era5": {"files": {"2023-07": "x.nc"}}}).era5.files == {"2023-07": "x.nc"}
