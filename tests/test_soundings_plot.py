"""The soundings-QC figure (hab.report.plots.soundings): station x month heatmaps that stay readable
at 80 station-months."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.report.plots.soundings import plot_soundings_qc, qc_grids

LAYER = (15000.0, 25000.0)
STATIONS = ["TUS", "ABQ", "EPZ", "FGZ", "VEF", "NKX", "OAK", "VBG", "EDW", "DRA",
            "SLC", "GJT", "DNR", "AMA", "MAF", "DDC", "LBF", "BOI", "REV", "MFR"]
MONTHS = ["2023-01", "2023-04", "2023-07", "2023-10"]


def qc_table(rng: np.random.Generator, stations: list[str] = STATIONS,
             months: list[str] = MONTHS) -> tuple[pd.DataFrame, pd.DataFrame]:
    """A QC table and top heights of the demo's size (20 stations x 4 months, 62 ascents each)."""
    rows, tops = [], []
    for m in months:
        for st in stations:
            missing = int(rng.integers(0, 8 if st not in ("VBG", "EDW") else 30))
            rejected = int(rng.integers(0, 4))
            ok = 62 - missing - rejected
            rows.append({"month": m, "station": st, "ascents": 62, "ok": ok, "ok_with_drops": int(rng.integers(0, 3)),
                         "rejected": rejected, "missing": missing})
            tops += [{"month": m, "station": st, "top_height_m": h} for h in rng.normal(28500, 3000, ok)]
    return pd.DataFrame(rows), pd.DataFrame(tops)


def test_grids_are_station_by_month() -> None:
    table, tops = qc_table(np.random.default_rng(1), STATIONS[:3], MONTHS[:2])
    stations, months, g = qc_grids(table, tops)
    assert stations == STATIONS[:3] and months == MONTHS[:2] and g["usable"].shape == (3, 2)
    row = table.iloc[4]  # 2023-04, ABQ
    assert g["usable"][1, 1] == pytest.approx(row["ok"] / 62) and g["missing"][1, 1] == row["missing"]
    mine = tops[(tops["month"] == "2023-04") & (tops["station"] == "ABQ")]["top_height_m"]
    assert g["top_km"][1, 1] == pytest.approx(mine.median() / 1000.0)


def test_a_station_without_a_month_is_blank() -> None:
    table, tops = qc_table(np.random.default_rng(2), STATIONS[:2], MONTHS[:2])
    table = table[~((table["station"] == "ABQ") & (table["month"] == "2023-01"))]
    _, _, g = qc_grids(table, tops)
    assert np.isnan(g["usable"][1, 0]) and np.isfinite(g["usable"][1, 1])


def test_eighty_station_months_fit_the_report_width(tmp_path) -> None:  # noqa: ANN001
    import matplotlib.image

    table, tops = qc_table(np.random.default_rng(3))
    out = tmp_path / "soundings_qc.png"
    plot_soundings_qc(table, tops, LAYER, out)
    height, width = matplotlib.image.imread(out).shape[:2]
    # one row per station, one column per month: about as wide as the report's other figures
    assert width < 1.5 * height + 900 and width <= 1800, (width, height)
    one_month, tops1 = qc_table(np.random.default_rng(4), STATIONS[:3], MONTHS[:1])
    plot_soundings_qc(one_month, tops1, LAYER, tmp_path / "one.png")
    with pytest.raises(ValueError, match="empty"):
        plot_soundings_qc(table.iloc[:0], tops, LAYER, tmp_path / "none.png")
