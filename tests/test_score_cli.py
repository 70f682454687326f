"""`hab forecast-score`: real ERA5 files and a wind cube scored through the command line."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from test_score import brute_column, make_cube

from hab.cli import main
from hab.score.algorithm import window_scores
from hab.winds.cube import write_cube


def run_cli(capsys, *argv: str) -> tuple[int, dict[str, str], str]:
    rc = main(["forecast-score", *argv])
    out, err = capsys.readouterr()
    fields = dict(line.split(": ", 1) for line in out.splitlines() if ": " in line)
    return rc, fields, err


def hand_score(path, lat, lon, start, hours, levels_hpa):
    """The score done by hand on the raw CDS file: nearest column, snapshots, level loop."""
    raw = xr.open_dataset(path)
    raw = raw.sel(pressure_level=[float(p) for p in levels_hpa])
    i = int(np.argmin(np.abs(raw.latitude.values - lat)))
    j = int(np.argmin(np.abs(raw.longitude.values - lon)))
    t = raw.valid_time.values
    start = np.datetime64(start)
    inside = (t >= start) & (t <= start + np.timedelta64(int(hours * 3600), "s"))
    u = raw.u.values[inside, :, i, j].astype(float)
    v = raw.v.values[inside, :, i, j].astype(float)
    return float(np.mean([brute_column(a, b) for a, b in zip(u, v)])), int(inside.sum())


@pytest.fixture
def era5_dir(fixtures_dir):
    return fixtures_dir / "era5"


def test_era5_window_matches_hand_computation(era5_dir, cfg, capsys):
    # the file holds 10-17 UTC of five days: this window takes 12-17 UTC and 10-12 UTC next day
    path = era5_dir / "euroc_2022_all_windows.nc"
    rc, out, err = run_cli(capsys, str(path), "--lat", "39.8", "--lon", "-8.7", "--start", "2022-10-13T12:00", "--hours", "24")
    assert rc == 0, err
    want, n = hand_score(path, 39.8, -8.7, "2022-10-13T12:00", 24.0, cfg.era5.pressure_levels_hpa)
    assert n == 9 and 0.0 < want < 1.0
    assert float(out["score"]) == pytest.approx(want, abs=1e-6)
    assert out["levels"].startswith("7 (150, 125, 100, 70, 50, 30, 20 hPa)")
    assert "9 snapshot(s) 2022-10-13T12:00:00 .. 2022-10-14T12:00:00" in out["window"]
    assert out["column"].startswith("39.7500 N, -8.7500 E")


def test_era5_single_snapshot_and_explicit_levels(era5_dir, capsys):
    path = era5_dir / "ndrt_2020_weather_data_ERA5_new.nc"
    levels = ["250", "200", "150", "100", "70", "50"]
    for lat, lon in ((34.0, -97.5), (34.0, -100.0), (31.0, -90.0)):
        rc, out, err = run_cli(capsys, str(path), "--lat", str(lat), "--lon", str(lon), "--hours", "0", "--levels", *levels)
        assert rc == 0, err
        want, n = hand_score(path, lat, lon, "2020-02-23T16:00", 0.0, levels)
        assert n == 1
        assert float(out["score"]) == pytest.approx(want, abs=1e-6)
        assert out["levels"].startswith("6 (250, 200, 150, 100, 70, 50 hPa)")


def test_era5_errors(era5_dir, capsys):
    path = era5_dir / "euroc_2022_all_windows.nc"
    rc, _, err = run_cli(capsys, str(path), "--lat", "39.5", "--lon", "-8.5", "--hours", "200")
    assert rc == 2 and "time axis" in err and str(path) in err
    rc, _, err = run_cli(capsys, str(path), "--lat", "45.0", "--lon", "-8.5", "--hours", "1")
    assert rc == 2 and "latitude" in err


def test_cube_through_the_command_line(tmp_path, cfg, capsys):
    rng = np.random.default_rng(21)
    cube = make_cube(rng, vertical="altitude", n_levels=12, nan_fraction=0.0)
    write_cube(cube, tmp_path / "synthetic.zarr")
    start = pd.Timestamp("2023-07-01T04:30")
    rc, out, err = run_cli(
        capsys, str(tmp_path / "synthetic.zarr"), "--lat", "31.1", "--lon", "-110.4", "--start", "2023-07-01T04:30Z", "--hours", "20"
    )
    assert rc == 0, err
    want = window_scores(cube, 31.1, -110.4, start.to_datetime64(), 20.0, cfg.score)[0]
    assert float(out["score"]) == pytest.approx(want, abs=1e-6)
    assert "7 snapshot(s) 2023-07-01T06:00:00 .. 2023-07-02T00:00:00" in out["window"]
    assert out["levels"].startswith("12 (15000, ")
    # a minimum speed above every wind leaves nothing to count
    rc, out, err = run_cli(capsys, str(tmp_path / "synthetic.zarr"), "--lat", "31.1", "--lon", "-110.4", "--min-speed", "1000")
    assert rc == 0 and float(out["score"]) == 0.0
    rc, _, err = run_cli(capsys, str(tmp_path / "synthetic.zarr"), "--lat", "31", "--lon", "-110", "--levels", "50")
    assert rc == 2 and "altitude" in err


def test_missing_file(tmp_path, capsys):
    rc, _, err = run_cli(capsys, str(tmp_path / "none.nc"), "--lat", "0", "--lon", "0")
    assert rc == 2 and "none.nc" in err


def test_era5_without_configured_levels(era5_dir, tmp_path, capsys):
    from hab.core.config import DEFAULT_CONFIG

    override = tmp_path / "levels.yaml"
    override.write_text("era5:\n  pressure_levels_hpa: [15, 12]\n")
    path = era5_dir / "euroc_2022_all_windows.nc"
    argv = [str(path), "--lat", "39.5", "--lon", "-8.5", "--config", str(DEFAULT_CONFIG), "--config", str(override)]
    rc, _, err = run_cli(capsys, *argv)
    assert rc == 2 and "none of the configured pressure levels" in err and str(path) in err
    rc, _, err = run_cli(capsys, *argv, "--levels", "15")
    assert rc == 2 and "15" in err
    rc, out, err = run_cli(capsys, *argv, "--levels", "100", "50", "--hours", "3")
    assert rc == 0, err
    assert out["levels"].startswith("2 (100, 50 hPa)")
