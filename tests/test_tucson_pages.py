"""The 16 real Tucson month pages (resources/real/tucson/, UWyo TEXT:LIST, gzipped) through `hab soundings
import`: every ascent on a page is written, rejected or skipped with its reason, and the winds written equal an
independent parse of the page's fixed-width table."""

from __future__ import annotations

import gzip
import re
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hab.cli import main
from hab.core.config import load_config
from hab.sources import raw, sounding_import, soundings
from hab.sources.soundings import NoSounding

PAGES = Path(__file__).resolve().parents[1] / "resources" / "real" / "tucson"
KNOT = 0.514444  # m/s per knot
WIDTH = 7  # the TEXT:LIST table's column width

# month -> (titles on the page, written, rejected by reason, skipped by reason, written ascents that cannot serve
# the flight layer, by reason: the month's manifest rejects them); docs/soundings-qc.md has the same table
EXPECTED = {
    "2016-01": (61, 61, {}, {}, {}),
    "2016-04": (56, 56, {}, {}, {"top_below_layer": 1}),
    "2016-07": (63, 62, {}, {"not_sounding_hour": 1}, {}),
    "2016-10": (57, 55, {}, {"not_sounding_hour": 2}, {"top_below_layer": 1}),
    "2017-01": (61, 61, {}, {}, {}),
    "2017-04": (50, 50, {}, {}, {}),
    "2017-07": (65, 62, {}, {"not_sounding_hour": 3}, {"top_below_layer": 1}),
    "2017-10": (60, 60, {}, {}, {}),
    "2018-01": (62, 62, {}, {}, {}),
    "2018-04": (58, 58, {}, {}, {"few_layer_levels": 1, "top_below_layer": 4}),
    "2018-07": (62, 62, {}, {}, {}),
    "2018-10": (61, 61, {}, {}, {"top_below_layer": 1}),
    "2019-01": (62, 62, {}, {}, {}),
    "2019-04": (60, 60, {}, {}, {"top_below_layer": 1}),
    "2019-07": (62, 62, {}, {}, {}),
    "2019-10": (59, 59, {}, {}, {}),
}
_TITLE = re.compile(r"^(\d{5}) (\w+) .*Observations at (\d\d)Z (\d\d) (\w{3}) (\d{4})\s*$")


def independent_parse(text: str) -> dict[pd.Timestamp, pd.DataFrame]:
    """Each ascent of a TEXT:LIST page by time: its table rows with PRES (hPa), HGHT (m), DRCT (deg) and SKNT
    converted to m/s, read by fixed 7-character columns. Written apart from hab's parser, on purpose."""
    out: dict[pd.Timestamp, pd.DataFrame] = {}
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        m = _TITLE.match(lines[i].strip())
        if not m:
            i += 1
            continue
        time = pd.Timestamp(f"{m[6]}-{m[5]}-{m[4]} {m[3]}:00")
        while not lines[i].split()[:2] == ["PRES", "HGHT"]:
            i += 1
        names = lines[i].split()
        i += 3  # names, units, dashes
        rows = []
        while i < len(lines) and lines[i][:WIDTH].strip().replace(".", "", 1).isdigit():
            cells = {n: lines[i][k * WIDTH:(k + 1) * WIDTH].strip() for k, n in enumerate(names)}
            rows.append({"pressure_hpa": float(cells["PRES"]),
                         "height_m": float(cells["HGHT"]) if cells["HGHT"] else np.nan,
                         "direction_deg": float(cells["DRCT"]) if cells["DRCT"] else np.nan,
                         "speed_ms": float(cells["SKNT"]) * KNOT if cells["SKNT"] else np.nan})
            i += 1
        out[time] = pd.DataFrame(rows)
    return out


def _not_on_page(station, time):
    raise NoSounding("not on the page")


@pytest.fixture(scope="module")
def cfg():
    return load_config()


FAST_MONTH = "2018-04"  # the page with the most ascents that cannot serve the flight layer: in every run


@pytest.mark.parametrize("month", [m if m == FAST_MONTH else pytest.param(m, marks=pytest.mark.slow)
                                   for m in sorted(EXPECTED)])  # ~4 s a page
def test_every_ascent_of_the_real_page_is_accounted_for_and_its_winds_are_the_page_s(month, cfg, tmp_path, capsys):
    page = PAGES / f"TUS_72274_{month}.txt.gz"
    text = gzip.decompress(page.read_bytes()).decode()
    titles = sum(1 for ln in text.splitlines() if _TITLE.match(ln.strip()))
    on_page, written, rejected, skipped, unusable = EXPECTED[month]
    assert titles == on_page
    out = tmp_path / month
    assert main(["soundings", "import", str(page), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    files = sorted((out / "TUS").glob("*.csv"))
    markers = sorted((out / "TUS").glob("*.rejected"))
    assert len(files) == written and len(markers) == sum(rejected.values())
    assert f"{page}: {on_page} ascent(s) of TUS: {written} written, 0 unchanged" in printed
    plan = sounding_import.plan_import([page], out, cfg.stations, cfg.soundings.hours_utc,
                                       layer_m=raw.flight_layer(cfg))
    (summary,) = plan.pages
    assert summary.accounted == summary.ascents == titles  # written (now unchanged) + rejected + skipped
    assert (summary.unchanged, dict(summary.rejected), dict(summary.skipped), dict(summary.unusable)) == (
        written, rejected, skipped, unusable)
    # the winds of three ascents, drawn by a seeded generator, against the independent parse
    tables = independent_parse(text)
    rng = np.random.default_rng([20240, int(month.replace("-", ""))])
    for path in rng.choice(files, size=3, replace=False):
        df = soundings.read_canonical(path)
        time = pd.Timestamp(df["time"].iloc[0])
        assert path.stem == f"{time:%Y%m%d%H}"
        want = tables[time]
        want = want[want["speed_ms"].notna() & want["direction_deg"].notna() & want["height_m"].notna()]
        got = df[df["u_ms"].notna()]
        first = want.drop_duplicates(["pressure_hpa", "height_m"])  # a level listed twice: the first one counts
        merged = got.merge(first, on=["pressure_hpa", "height_m"], how="left", suffixes=("", "_page"),
                           validate="one_to_one")
        assert merged["speed_ms_page"].notna().all(), f"{path}: a written wind level that is not on the page"
        np.testing.assert_allclose(merged["speed_ms"], merged["speed_ms_page"], rtol=1e-6, atol=1e-5)
        np.testing.assert_array_equal(merged["direction_deg"], merged["direction_deg_page"])
        rad = np.deg2rad(merged["direction_deg_page"])
        np.testing.assert_allclose(merged["u_ms"], -merged["speed_ms_page"] * np.sin(rad), atol=2e-5)
        np.testing.assert_allclose(merged["v_ms"], -merged["speed_ms_page"] * np.cos(rad), atol=2e-5)
        # wind levels of the page not written: only those the level rules dropped and counted (e.g. the 100 kft
        # wind level listed after the top pressure level, at its pressure a few metres lower: `descent`)
        counts = soundings.read_qc(soundings.qc_path(path))
        lost = len(want) - len(got)
        dropped = counts["dropped_duplicate"] + counts["dropped_descent"] + counts["dropped_not_rising"]
        assert 0 <= lost <= dropped + counts["winds_blanked"], f"{path}: {lost} of {len(want)} wind levels lost"
        assert want["height_m"].max() - got["height_m"].max() < 1000.0
    # the month built from what was written: the ascents that cannot serve the flight layer are its rejected ones
    tus = cfg.with_("stations", (cfg.station("TUS"),))
    manifest = raw.build_soundings_month(tus, month, out, _not_on_page, progress=False)
    status = manifest["status"].value_counts().to_dict()
    assert status.get("ok", 0) == written - sum(unusable.values())
    assert status.get("rejected", 0) == sum(unusable.values())
    assert dict(manifest.loc[manifest["status"] == "rejected", "reason"].value_counts()) == unusable
    assert len(manifest) == len(manifest[manifest["status"] == "missing"]) + written


def test_the_expected_table_covers_every_vendored_page():
    assert sorted(p.name for p in PAGES.glob("*.txt.gz")) == [f"TUS_72274_{m}.txt.gz" for m in sorted(EXPECTED)]
    assert sum(v[0] for v in EXPECTED.values()) == 959
    assert Counter(k for v in EXPECTED.values() for k in v[3]) == {"not_sounding_hour": 3}


def _edit_speeds(text: str, title: str, edit) -> str:
    """`text` with the SKNT column of the ascent `title` replaced row by row: ``edit(k, knots) -> knots | None``
    (k counts the ascent's table rows; None keeps the row)."""
    lines = text.split("\n")
    i = next(k for k, ln in enumerate(lines) if title in ln)
    while lines[i].split()[:2] != ["PRES", "HGHT"]:
        i += 1
    a, b = 7 * WIDTH, 8 * WIDTH  # SKNT, the 8th column
    k, i = 0, i + 3
    while lines[i][:WIDTH].strip().replace(".", "", 1).isdigit():
        cell = lines[i][a:b].strip()
        new = edit(k, int(cell)) if cell else None
        if new is not None:
            lines[i] = lines[i][:a] + f"{new:{WIDTH}d}" + lines[i][b:]
        k, i = k + 1, i + 1
    return "\n".join(lines)


def test_a_few_absurd_speeds_cost_their_levels_and_a_scaled_ascent_costs_itself_never_the_page(tmp_path, capsys):
    month, title = "2017-01", "Observations at 00Z 27 Jan 2017"  # the page's fastest jet: 155 kt
    text = gzip.decompress((PAGES / f"TUS_72274_{month}.txt.gz").read_bytes()).decode()
    clean = tmp_path / "clean" / month
    (tmp_path / "clean.txt").write_text(text)
    assert main(["soundings", "import", str(tmp_path / "clean.txt"), "--out", str(clean)]) == 0
    wild = dict(zip(range(5, 10), (240, 310, 275, 290, 250)))  # 5 lower levels of 5-20 kt now 240-310 kt
    spiked = tmp_path / "spiked.txt"
    spiked.write_text(_edit_speeds(text, title, lambda k, kt: wild.get(k)))
    out = tmp_path / "spiked" / month
    capsys.readouterr()
    assert main(["soundings", "import", str(spiked), "--out", str(out)]) == 0
    assert f"{spiked}: 61 ascent(s) of TUS: 61 written, 0 unchanged, 0 rejected" in capsys.readouterr().out
    for path in sorted((clean / "TUS").glob("*.csv")):
        got, want = soundings.read_canonical(out / "TUS" / path.name), soundings.read_canonical(path)
        if path.stem != "2017012700":
            assert got.equals(want)
            continue
        hit = want["speed_ms"].notna() & ~got["speed_ms"].notna()
        assert int(hit.sum()) == 5 and hit[hit].index.max() < 12  # exactly the edited lower levels lost their wind
        assert got[~hit].equals(want[~hit]) and got["temperature_c"].equals(want["temperature_c"])
        counts = soundings.read_qc(soundings.qc_path(out / "TUS" / path.name))
        assert (counts["winds_blanked"], counts["wind_spikes"]) == (5, 5)
    scaled = tmp_path / "scaled.txt"
    scaled.write_text(_edit_speeds(text, title, lambda k, kt: round(kt * 1.94)))  # knots read as if in ~m/s x 1.94
    out = tmp_path / "scaled" / month
    assert main(["soundings", "import", str(scaled), "--out", str(out)]) == 0
    printed = capsys.readouterr()
    assert f"{scaled}: 61 ascent(s) of TUS: 60 written, 0 unchanged, 1 rejected (1 wrong wind unit)" in printed.out
    assert "2017-01-27 00Z rejected" in printed.err and "wrong unit" in printed.err
    assert not (out / "TUS" / "2017012700.csv").exists()
    reason, message, _ = soundings.read_rejected(out / "TUS" / "2017012700.rejected")
    assert reason == "wrong_unit" and "scaled.txt (72274 TUS Tucson Observations at 00Z 27 Jan 2017)" in message
    assert len(list((out / "TUS").glob("*.csv"))) == 60
