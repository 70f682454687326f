"""ERA5: the monthly CDS request, the download's retries and atomicity, and the canonical reader."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import requests
import xarray as xr

from hab.sources import era5
from hab.sources.era5 import CdsCredentialsError, Era5Error
from hab.sources.retry import DownloadError

LEVELS = [20, 30, 50, 70, 100, 125, 150]
FIXTURES = ["euroc_2022_all_windows.nc", "ndrt_2020_weather_data_ERA5_new.nc"]


@pytest.fixture
def euroc(fixtures_dir) -> Path:
    return fixtures_dir / "era5" / "euroc_2022_all_windows.nc"


def _fast(cfg, retries=3, backoff_s=1.5):
    return cfg.with_("era5.retries", retries, "era5.backoff_s", backoff_s)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# --------------------------------------------------------------------------- request


def test_request_for_month_asks_for_the_configured_month_region_levels_and_hours(cfg):
    req = era5.request_for_month(cfg, "2023-02")
    assert cfg.era5.dataset == "reanalysis-era5-pressure-levels"
    assert req["product_type"] == ["reanalysis"]
    assert req["variable"] == ["u_component_of_wind", "v_component_of_wind", "geopotential"]
    assert req["pressure_level"] == [str(p) for p in LEVELS]
    assert req["year"] == ["2023"] and req["month"] == ["02"]
    assert req["day"] == [f"{d:02d}" for d in range(1, 29)]
    assert req["time"] == ["00:00", "12:00"]
    assert req["area"] == [45.0, -125.0, 30.0, -100.0]  # N, W, S, E
    assert req["data_format"] == "netcdf"
    assert len(era5.request_for_month(cfg, "2023-07")["day"]) == 31


# --------------------------------------------------------------------------- canonical reader


@pytest.mark.parametrize("name", FIXTURES)
def test_new_layout_fixtures_read_to_the_canonical_form(fixtures_dir, name):
    path = fixtures_dir / "era5" / name
    ds = era5.open_canonical(path, LEVELS)
    assert ds["u"].dims == ("time", "level", "latitude", "longitude")
    assert list(ds["level"].values) == [150, 125, 100, 70, 50, 30, 20]
    assert np.all(np.diff(ds["latitude"].values) > 0)
    lon = ds["longitude"].values
    assert np.all(np.diff(lon) > 0) and lon.min() >= -180 and lon.max() < 180
    assert ds["time"].dtype == np.dtype("datetime64[ns]")
    for var, unit in (("u", "m s-1"), ("v", "m s-1"), ("z", "m2 s-2")):
        assert ds[var].dtype == np.float32
        assert ds[var].attrs["units"] == unit
    assert set(ds.data_vars) == {"u", "v", "z"}
    # the values follow their coordinates through the renaming and sorting
    with xr.open_dataset(path) as raw:
        t, lat, lon0 = raw.valid_time.values[-1], float(raw.latitude[0]), float(raw.longitude[-1])
        want = raw["u"].sel(valid_time=t, pressure_level=50.0, latitude=lat, longitude=lon0).item()
        zwant = raw["z"].sel(valid_time=t, pressure_level=20.0, latitude=lat, longitude=lon0).item()
    got = ds["u"].sel(time=t, level=50.0, latitude=lat, longitude=lon0).item()
    assert got == pytest.approx(want)
    # geopotential of 20 hPa is ~26.5 km * g: m2/s2, not metres
    z20 = ds["z"].sel(time=t, level=20.0, latitude=lat, longitude=lon0).item()
    assert z20 == pytest.approx(zwant) and 2.4e5 < z20 < 2.8e5


def _old_layout(src: Path, dst: Path) -> None:
    """The euroc fixture as the old CDS delivered it: time/level dims, int levels, 0..360
    longitudes, and an expver dimension splitting the month into ERA5 (1) and ERA5T (5)."""
    with xr.open_dataset(src) as ds:
        ds = ds.load()
    ds = ds.drop_vars(["expver", "number"]).rename({"valid_time": "time", "pressure_level": "level"})
    ds = ds.assign_coords(level=ds["level"].astype("int32"), longitude=ds["longitude"] % 360)
    half = ds.sizes["time"] // 2
    first = ds.where(ds["time"] < ds["time"][half])
    second = ds.where(ds["time"] >= ds["time"][half])
    old = xr.concat([first, second], dim=xr.DataArray([1, 5], dims="expver", name="expver"))
    old = old.transpose("time", "expver", "level", "latitude", "longitude")
    for v in ("u", "v", "z", "t"):
        old[v].attrs = ds[v].attrs
    old.to_netcdf(dst)


def test_old_layout_reads_to_the_same_canonical_dataset(euroc, tmp_path):
    old = tmp_path / "old.nc"
    _old_layout(euroc, old)
    with xr.open_dataset(old) as raw:
        assert {"time", "level", "expver"} <= set(raw.dims) and float(raw.longitude.min()) > 180
    a = era5.open_canonical(old, LEVELS)
    b = era5.open_canonical(euroc, LEVELS)
    xr.testing.assert_allclose(a[["u", "v", "z"]], b[["u", "v", "z"]])
    assert a["longitude"].values.max() < 0  # 351..352 E became -9..-8
    assert not np.isnan(a["u"].values).any()  # the two expver halves were combined


def test_an_ensemble_member_dimension_of_size_one_is_dropped(euroc, tmp_path):
    with xr.open_dataset(euroc) as ds:
        ds = ds.load()
    ds.drop_vars("number").expand_dims(number=[0]).to_netcdf(tmp_path / "n.nc")
    ds2 = era5.open_canonical(tmp_path / "n.nc", LEVELS)
    assert "number" not in ds2.coords and ds2["u"].dims == ("time", "level", "latitude", "longitude")


def test_without_levels_all_levels_are_kept_in_decreasing_pressure(euroc):
    ds = era5.open_canonical(euroc)
    assert ds.sizes["level"] == 37 and ds["level"].values[0] == 1000 and ds["level"].values[-1] == 1


def _held_copy(src: Path, dst: Path, fmt: str, old_layout: bool = False) -> Path:
    """The fixture in the netCDF format `fmt`, coordinates first (as the CDS writes them), in the new or old
    CDS layout; netCDF3 copies of the old layout have the time as record dimension and packed shorts, as
    the old CDS netCDF3 files."""
    if old_layout:
        _old_layout(src, dst.with_suffix(".tmp.nc"))
        src = dst.with_suffix(".tmp.nc")
    with xr.open_dataset(src) as ds:
        ds = ds.load()
    out = xr.Dataset(coords={k: ds[k] for k in ds.coords}, attrs=ds.attrs)
    for v in ("z", "t", "u", "v"):
        out[v] = ds[v]
        out[v].encoding = {}
    kw: dict = {"format": fmt, "engine": "netcdf4"}
    if old_layout and fmt.startswith("NETCDF3"):
        kw["unlimited_dims"] = ["time"]
        kw["encoding"] = {v: {"dtype": "int16", "scale_factor": float(abs(out[v]).max()) / 32000.0, "add_offset": 0.0,
                              "_FillValue": np.int16(-32767)} for v in ("u", "v", "z")}
    out.to_netcdf(dst, **kw)
    return dst


def test_an_interrupted_copy_of_a_classic_file_reads_as_wrong_winds_without_the_size_check(euroc, tmp_path):
    held = _held_copy(euroc, tmp_path / "held.nc", "NETCDF3_64BIT")
    data = held.read_bytes()
    cut = tmp_path / "copy.nc"
    cut.write_bytes(data[: int(len(data) * 0.9)])  # the copy stopped at 90 %
    with xr.open_dataset(held) as whole, xr.open_dataset(cut, engine="netcdf4") as part:
        error = float(abs(part["v"] - whole["v"]).max())  # the library reads it: v's later values are zeros
    assert error > 20.0
    with pytest.raises(Era5Error, match=r"copy\.nc: truncated netCDF file: the file is \d+ bytes but its header "
                                        r"declares 10 variable\(s\) that end at byte \d+ \(variable v\): cut short"):
        era5.open_canonical(cut, LEVELS)


@pytest.mark.parametrize("fmt, old_layout", [("NETCDF4", False), ("NETCDF4", True), ("NETCDF3_64BIT", False),
                                             ("NETCDF3_64BIT", True), ("NETCDF3_CLASSIC", True),
                                             ("NETCDF4_CLASSIC", False)])
def test_every_truncated_era5_file_is_an_error_naming_it(euroc, fixtures_dir, tmp_path, fmt, old_layout):
    held = _held_copy(euroc, tmp_path / "held.nc", fmt, old_layout)
    whole = era5.open_canonical(held, LEVELS)
    xr.testing.assert_allclose(whole[["u", "v"]], era5.open_canonical(euroc, LEVELS)[["u", "v"]], atol=2e-3)
    data = held.read_bytes()
    n = len(data)
    for size in sorted({2, 6, 40, 300, 2000, n // 4, n // 2, int(n * 0.9), n - 1000, n - 4, n - 1}):
        bad = tmp_path / f"cut_{size}.nc"
        bad.write_bytes(data[:size])
        with pytest.raises(Era5Error, match=rf"cut_{size}\.nc: (truncated netCDF file|cannot read|not a netCDF)"):
            era5.open_canonical(bad, LEVELS)
    # the real fixtures themselves are whole, and a file with bytes beyond its end is not refused
    for name in FIXTURES:
        assert era5.open_canonical(fixtures_dir / "era5" / name, LEVELS).sizes["level"] == 7
    longer = tmp_path / "longer.nc"
    longer.write_bytes(data + b"\0" * 100)
    assert era5.open_canonical(longer, LEVELS).sizes["time"] == whole.sizes["time"]


def test_the_truncation_message_says_what_the_header_or_superblock_declares(euroc, tmp_path):
    data = euroc.read_bytes()
    (tmp_path / "h5.nc").write_bytes(data[: len(data) // 2])
    with pytest.raises(Era5Error, match=rf"h5\.nc: truncated netCDF file: the file is {len(data) // 2} bytes but its "
                                        rf"HDF5 superblock says it ends at byte {len(data)}: cut short"):
        era5.open_canonical(tmp_path / "h5.nc")
    rec = _held_copy(euroc, tmp_path / "rec.nc", "NETCDF3_64BIT", old_layout=True).read_bytes()
    (tmp_path / "rec_cut.nc").write_bytes(rec[:-10])
    with pytest.raises(Era5Error, match=r"rec_cut\.nc: truncated netCDF file: .* 40 record\(s\) that end at byte"):
        era5.open_canonical(tmp_path / "rec_cut.nc")
    (tmp_path / "head.nc").write_bytes(rec[:200])
    with pytest.raises(Era5Error, match=r"head\.nc: truncated netCDF file: the file is 200 bytes and its header is"):
        era5.open_canonical(tmp_path / "head.nc")


@pytest.mark.parametrize("var", ["u", "v", "z"])
def test_file_missing_a_variable_is_an_error_naming_it(euroc, tmp_path, var):
    with xr.open_dataset(euroc) as ds:
        ds.drop_vars(var).to_netcdf(tmp_path / "nov.nc")
    with pytest.raises(Era5Error, match=rf"nov.nc: missing variable\(s\) \['{var}'\]"):
        era5.open_canonical(tmp_path / "nov.nc", LEVELS)


def test_missing_requested_levels_are_an_error_naming_file_and_levels(euroc):
    with pytest.raises(Era5Error, match=r"euroc_2022_all_windows.nc: missing pressure level\(s\) \['15', '600.5'\]"):
        era5.open_canonical(euroc, [15, 20, 600.5])


@pytest.mark.parametrize(
    "content, why",
    [(b"<!DOCTYPE html><html><body>Service unavailable</body></html>", "HTML"),
     (b"GRIB\x00\x00\x01", "GRIB"), (b"PK\x03\x04", "zip"), (b"", "empty")],
)
def test_a_file_that_is_not_netcdf_is_an_error_saying_what_it_is(tmp_path, content, why):
    path = tmp_path / "x.nc"
    path.write_bytes(content)
    with pytest.raises(Era5Error, match=rf"x.nc: not a netCDF file: .*{why}"):
        era5.open_canonical(path)


def test_wrong_units_are_an_error(euroc, tmp_path):
    with xr.open_dataset(euroc) as ds:
        ds = ds.load()
    ds["z"].attrs["units"] = "m"  # geopotential height, not geopotential
    ds.to_netcdf(tmp_path / "gh.nc")
    with pytest.raises(Era5Error, match="variable z has units 'm'"):
        era5.open_canonical(tmp_path / "gh.nc")


# --------------------------------------------------------------------------- download


class FlakyClient:
    """A CDS client whose first calls fail like the network does, then delivers `source`."""

    def __init__(self, source: Path, failures: list[BaseException]):
        self.source, self.failures, self.calls = source, list(failures), []

    def retrieve(self, name, request, target=None):
        self.calls.append((name, request, target))
        if self.failures:
            Path(target).write_bytes(b"CDF\x01 half a file")  # an interrupted transfer
            raise self.failures.pop(0)
        shutil.copy(self.source, target)


def _http_error(status: int) -> requests.HTTPError:
    resp = requests.Response()
    resp.status_code = status
    return requests.HTTPError(f"{status} error", response=resp)


def test_download_retries_transient_failures_with_exponential_backoff(cfg, euroc, tmp_path):
    out = tmp_path / "era5" / "2023-07.nc"
    client = FlakyClient(euroc, [requests.ConnectionError("reset by peer"), _http_error(503)])
    sleeps: list[float] = []
    era5.download_month(_fast(cfg), "2023-07", out, client=client, sleep=sleeps.append)
    assert sleeps == [1.5, 3.0]
    assert len(client.calls) == 3
    name, request, target = client.calls[-1]
    assert name == "reanalysis-era5-pressure-levels" and request == era5.request_for_month(cfg, "2023-07")
    assert Path(target).name != out.name  # downloaded under a temporary name, then renamed
    assert era5.open_canonical(out, LEVELS).sizes["level"] == 7
    assert _leftovers(out.parent) == []


def test_download_that_keeps_failing_leaves_no_file(cfg, euroc, tmp_path):
    out = tmp_path / "2023-07.nc"
    client = FlakyClient(euroc, [requests.ConnectionError("down")] * 5)
    sleeps: list[float] = []
    with pytest.raises(DownloadError, match="ERA5 2023-07 from the CDS: giving up after 3 attempts"):
        era5.download_month(_fast(cfg, retries=2), "2023-07", out, client=client, sleep=sleeps.append)
    assert sleeps == [1.5, 3.0]
    assert not out.exists() and _leftovers(tmp_path) == []


def test_permanent_errors_are_not_retried(cfg, euroc, tmp_path):
    client = FlakyClient(euroc, [_http_error(400)])
    sleeps: list[float] = []
    with pytest.raises(requests.HTTPError):
        era5.download_month(_fast(cfg), "2023-07", tmp_path / "a.nc", client=client, sleep=sleeps.append)
    assert sleeps == [] and len(client.calls) == 1 and list(tmp_path.iterdir()) == []


def test_a_download_without_the_configured_levels_never_gets_its_final_name(cfg, euroc, tmp_path):
    with xr.open_dataset(euroc) as ds:
        ds.sel(pressure_level=[1000.0, 850.0]).to_netcdf(tmp_path / "low.nc")
    out = tmp_path / "out" / "2023-07.nc"
    with pytest.raises(Era5Error, match=r"2023-07.nc: missing pressure level"):
        era5.download_month(_fast(cfg), "2023-07", out, client=FlakyClient(tmp_path / "low.nc", []))
    assert not out.exists() and _leftovers(out.parent) == []


def test_missing_credentials_give_one_message_saying_how_to_get_a_key(cfg, tmp_path, monkeypatch):
    monkeypatch.delenv("CDSAPI_URL", raising=False)
    monkeypatch.delenv("CDSAPI_KEY", raising=False)
    monkeypatch.setenv("CDSAPI_RC", str(tmp_path / "no-such-cdsapirc"))
    with pytest.raises(CdsCredentialsError, match="how-to-api") as info:
        era5.download_month(cfg, "2023-07", tmp_path / "x.nc")
    assert "CDSAPI_KEY" in str(info.value) and "no-such-cdsapirc" in str(info.value)
    assert not (tmp_path / "x.nc").exists()


def test_credentials_from_the_environment_are_found(monkeypatch, tmp_path):
    monkeypatch.setenv("CDSAPI_RC", str(tmp_path / "none"))
    monkeypatch.setenv("CDSAPI_URL", "https://cds.climate.copernicus.eu/api")
    monkeypatch.setenv("CDSAPI_KEY", "abcd-1234")
    assert era5.cds_credentials() == ("https://cds.climate.copernicus.eu/api", "abcd-1234")
