"""The offline source's regional climatologies: the south-western tables as before, the equatorial
region's QBO and its own weather."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from test_offline import _columns

from hab.core.config import ConfigError, load_config
from hab.score.algorithm import column_scores
from hab.sources import offline
from hab.sources.climates import EQUATORIAL, SOUTHWEST, WIND_KNOTS_KM, climate_tables
from hab.sources.nature import Climatology


def test_unknown_climate_names_the_known_ones():
    assert climate_tables("equatorial") is EQUATORIAL
    with pytest.raises(ValueError, match="southwest"):
        climate_tables("arctic")


def test_southwest_anchor_month_is_its_table():
    clim = Climatology.for_month(pd.Timestamp("2023-01-01"), SOUTHWEST)
    assert np.array_equal(clim.u_ms, SOUTHWEST.u_ms[0])
    assert np.allclose(clim.u(WIND_KNOTS_KM * 1000.0, 35.0), SOUTHWEST.u_ms[0])
    assert not SOUTHWEST.qbo_ms(pd.Timestamp("2023-01-01")).any()


def test_qbo_descends_a_km_a_month_and_turns_over_in_its_period():
    jan = EQUATORIAL.qbo_ms(pd.Timestamp("2023-01-01"))
    feb = EQUATORIAL.qbo_ms(pd.Timestamp("2023-02-01"))
    later = EQUATORIAL.qbo_ms(pd.Timestamp("2023-01-01") + pd.DateOffset(months=14))  # half a 28-month period
    k24, k22 = list(WIND_KNOTS_KM).index(24.0), list(WIND_KNOTS_KM).index(22.0)
    assert jan[k24] == pytest.approx(EQUATORIAL.qbo_amplitude_ms[k24])  # the westerly maximum at 24 km
    # one month on, the phase that was 1 km higher is at 24 km: cos(2 pi / 28) of the amplitude
    assert feb[k24] == pytest.approx(EQUATORIAL.qbo_amplitude_ms[k24] * np.cos(2 * np.pi / 28))
    assert later[k24] == pytest.approx(-EQUATORIAL.qbo_amplitude_ms[k24])  # easterly half a period later
    assert not jan[WIND_KNOTS_KM < 18].any() and jan[k22] > 0
    clim = Climatology.for_month(pd.Timestamp("2023-01-01"), EQUATORIAL)
    assert np.allclose(clim.u_ms, EQUATORIAL.u_ms[0] + jan)  # the January table with the month's QBO


@pytest.fixture(scope="module")
def regions():
    cfg = load_config()
    return cfg, cfg.for_region("equatorial")


def test_equatorial_region_has_its_own_weather_and_more_diversity(regions):
    home, eq = regions
    assert eq.region.climate == "equatorial" and eq.region.name == "equatorial" and not eq.regions
    u_home, v_home = _columns(offline.nature_run(home, "2023-10"), n=600, box=home.region)
    u_eq, v_eq = _columns(offline.nature_run(eq, "2023-10"), n=600, box=eq.region)
    # October: the south-west's westerlies give few opposing winds; weak tropical winds and the QBO's shear many
    assert (column_scores(u_eq, v_eq) > 0).mean() > 0.9 > 0.5 > (column_scores(u_home, v_home) > 0).mean()
    assert abs(u_eq.mean()) < 10 and 2 < np.median(np.sqrt(0.5 * (u_eq.var(0) + v_eq.var(0)))) < 8
    # its own random modes: not the south-west's drawn again
    nr_home, nr_eq = offline.nature_run(home, "2023-10"), offline.nature_run(eq, "2023-10")
    assert not np.allclose(nr_home.anomalies[0].modes.kx, nr_eq.anomalies[0].modes.kx)


def test_tropical_tropopause_is_high_and_cold(regions):
    _, eq = regions
    clim = offline.nature_run(eq, "2023-01").climate
    assert clim.tropopause_m == pytest.approx(17000.0) and clim.temperature(17000.0) < 195.0
    assert 20000.0 < clim.zeta_of_pressure(50.0) < 21500.0  # the 50 hPa surface near 20.6 km, as in the tropics


def test_region_overlay_errors_name_the_region(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("regions: {equatorial: {region: {lat_min: 10.0, lat_max: -5.0}}}\n")
    cfg = load_config("config/config.yaml", bad)  # the home config is fine: the region fails where it is built
    with pytest.raises(ConfigError, match=r"regions\.equatorial .*empty bounds"):
        cfg.for_region("equatorial")
    same = tmp_path / "same.yaml"
    same.write_text("regions: {southwest: {region: {climate: equatorial},\n"
                    "  stations: [{id: SKBO, wmo: 80222, name: Bogota, lat: 4.7, lon: -74.15}]}}\n")
    with pytest.raises(ConfigError, match="regions.southwest: the name is the home region's"):
        load_config("config/config.yaml", same)
    with pytest.raises(ConfigError, match="no region 'arctic'"):
        load_config().for_region("arctic")
