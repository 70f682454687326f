"""Vertical binning of ascents (hab.winds.binning), on real Tucson soundings and hand cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hab.core.config import WindsConfig
from hab.core.geo import wind_components
from hab.winds.binning import altitude_levels, bin_ascent, nearest_in_window

KNOT_MS = 0.514444


def parse_uwyo_text(text: str) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """Minimal independent parse of the TEXT:LIST month: (title, height m, u m/s, v m/s) per ascent.

    Fixed-width 7-character columns PRES HGHT TEMP DWPT RELH MIXR DRCT SKNT ...; rows without
    wind are dropped; heights are made strictly increasing by dropping rows that do not climb
    (the canonical CSV's rule).
    """
    out = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if "Observations at" not in lines[i]:
            i += 1
            continue
        title = lines[i].strip()
        i += 1
        dashes = 0
        while dashes < 2:
            dashes += lines[i].startswith("-----")
            i += 1
        h, d, s = [], [], []
        while i < len(lines) and not lines[i].startswith("Station information"):
            row = lines[i]
            fields = [row[k * 7 : (k + 1) * 7].strip() for k in range(8)]
            i += 1
            if not (fields[1] and fields[6] and fields[7]):
                continue
            h.append(float(fields[1]))
            d.append(float(fields[6]))
            s.append(float(fields[7]) * KNOT_MS)
        h, d, s = np.array(h), np.array(d), np.array(s)
        keep = np.ones(h.size, bool)
        top = -np.inf
        for k in range(h.size):
            keep[k] = h[k] > top
            top = max(top, h[k])
        u, v = wind_components(s[keep], d[keep])
        out.append((title, h[keep], u, v))
    return out


def brute_force_bins(h, u, v, levels, bin_m):
    """Independent loop version of the documented rule."""
    half = bin_m / 2

    def direct(c):
        best = None
        for k in range(h.size):
            dist = abs(h[k] - c)
            if dist <= half and (best is None or dist < abs(h[best] - c)):
                best = k  # strict '<' keeps the lower one on ties (rows are ascending)
        return best

    ub = np.full(len(levels), np.nan)
    vb = np.full(len(levels), np.nan)
    for j, c in enumerate(levels):
        k = direct(c)
        if k is not None:
            ub[j], vb[j] = u[k], v[k]
            continue
        below = above = None
        c2 = c - bin_m
        while c2 >= h.min() - half:
            if (kb := direct(c2)) is not None:
                below = (c2, kb)
                break
            c2 -= bin_m
        c2 = c + bin_m
        while c2 <= h.max() + half:
            if (ka := direct(c2)) is not None:
                above = (c2, ka)
                break
            c2 += bin_m
        if below and above:
            f = (c - below[0]) / (above[0] - below[0])
            ub[j] = u[below[1]] + f * (u[above[1]] - u[below[1]])
            vb[j] = v[below[1]] + f * (v[above[1]] - v[below[1]])
    return ub, vb


@pytest.fixture(scope="module")
def tucson(fixtures_dir):
    return parse_uwyo_text((fixtures_dir / "uwyo-text" / "TUS_72274_2019-09.txt").read_text())


def test_default_levels_are_46_from_15_to_26_25_km():
    levels = altitude_levels(WindsConfig())
    assert levels.size == 46
    assert levels[0] == 15000.0 and levels[-1] == 26250.0
    assert np.all(np.diff(levels) == 250.0)


def test_levels_reject_a_range_that_is_not_a_multiple_of_the_bin():
    with pytest.raises(ValueError, match=r"altitude_min_m = 100 m is not a multiple of bin_m = 250 m"):
        altitude_levels(WindsConfig(altitude_min_m=15000, altitude_max_m=15100, bin_m=250))


def test_tucson_month_matches_brute_force(tucson):
    assert len(tucson) == 60
    levels = altitude_levels(WindsConfig())
    n_filled = 0
    for title, h, u, v in tucson:
        ub, vb = bin_ascent(h, u, v, levels, where=title)
        eu, ev = brute_force_bins(h, u, v, levels, 250.0)
        np.testing.assert_allclose(ub, eu, rtol=0, atol=1e-12, err_msg=title)
        np.testing.assert_allclose(vb, ev, rtol=0, atol=1e-12, err_msg=title)
        n_filled += int(np.isfinite(ub).sum())
    # Most Tucson ascents reach 30 hPa (~24 km): the month fills most of the 60 x 46 bins.
    assert n_filled > 0.6 * 60 * 46


def test_first_tucson_ascent_known_values(tucson):
    """00Z 1 Sep 2019: the 20 750 m bin takes the 20 726 m reading (55 deg, 23 kt)."""
    title, h, u, v = tucson[0]
    assert "00Z 01 Sep 2019" in title
    levels = altitude_levels(WindsConfig())
    ub, vb = bin_ascent(h, u, v, levels)
    j = int(np.flatnonzero(levels == 20750.0)[0])
    eu, ev = wind_components(23 * KNOT_MS, 55.0)
    assert ub[j] == pytest.approx(float(eu)) and vb[j] == pytest.approx(float(ev))
    # The ascent ends at 31 758 m: no bin of the range is above its top.
    assert np.isfinite(ub).all()


def test_paper_example_nearest_reading_wins():
    levels = np.array([15750.0, 16000.0, 16250.0])
    h = np.array([15998.0, 16103.0])
    u = np.array([1.0, 2.0])
    v = np.array([-1.0, -2.0])
    ub, vb = bin_ascent(h, u, v, levels)
    assert ub[1] == 1.0 and vb[1] == -1.0  # 15 998 m beats 16 103 m for the 16 000 m bin
    # 16 103 m is 147 m from 16 250 m: outside that bin's window, and no filled bin above it.
    assert np.isnan(ub[2])
    assert np.isnan(ub[0])  # 15 998 m is 248 m from 15 750 m: below the lowest filled bin


def test_tie_goes_to_the_lower_reading_and_window_bound_is_inclusive():
    idx = nearest_in_window(np.array([875.0, 1125.0]), np.array([1000.0, 750.0, 1250.0, 1400.0]), 125.0)
    assert idx.tolist() == [0, 0, 1, -1]


def test_empty_bins_between_filled_ones_are_linear():
    levels = 15000.0 + 250.0 * np.arange(8)
    h = np.array([15000.0, 16000.0, 16500.0])  # bins 15 250..15 750 and 16 250 are empty
    u = np.array([0.0, 8.0, 4.0])
    v = np.array([10.0, 2.0, 0.0])
    ub, vb = bin_ascent(h, u, v, levels)
    np.testing.assert_allclose(ub[:5], [0.0, 2.0, 4.0, 6.0, 8.0])
    np.testing.assert_allclose(vb[:5], [10.0, 8.0, 6.0, 4.0, 2.0])
    assert ub[5] == pytest.approx(6.0) and vb[5] == pytest.approx(1.0)
    assert ub[6] == 4.0
    assert np.isnan(ub[7]) and np.isnan(vb[7])  # above the top


def test_gap_across_the_bottom_of_the_range_is_bridged_by_the_ascent():
    """A reading at 14 500 m and the next at 15 600 m: the 15 000 m bin is inside the ascent."""
    levels = 15000.0 + 250.0 * np.arange(4)
    ub, _ = bin_ascent(np.array([14500.0, 15600.0]), np.array([0.0, 11.0]), np.zeros(2), levels)
    # 14 500 fills the 14 500 bin, 15 600 the 15 500 bin; 15 000 and 15 250 lie between them.
    np.testing.assert_allclose(ub[:3], [5.5, 8.25, 11.0])
    assert math.isnan(ub[3])


def test_missing_winds_are_dropped_and_an_ascent_without_any_gives_all_nan():
    levels = 15000.0 + 250.0 * np.arange(3)
    ub, vb = bin_ascent(np.array([15000.0, 15250.0]), np.array([np.nan, 3.0]), np.array([1.0, 4.0]), levels)
    assert np.isnan(ub[0]) and ub[1] == 3.0 and vb[1] == 4.0
    ub, vb = bin_ascent(np.array([1000.0, 9000.0]), np.array([1.0, 2.0]), np.array([1.0, 2.0]), levels)
    assert np.isnan(ub).all() and np.isnan(vb).all()  # burst below the range
    ub, _ = bin_ascent(np.array([]), np.array([]), np.array([]), levels)
    assert np.isnan(ub).all()


def test_non_increasing_heights_are_an_error_naming_the_ascent():
    with pytest.raises(ValueError, match="TUS 2023010100.*strictly increasing"):
        bin_ascent(np.array([15000.0, 14900.0]), np.ones(2), np.ones(2), np.array([15000.0, 15250.0]),
                   where="TUS 2023010100")


def test_nearest_in_window_without_measurements_is_all_minus_one():
    out = nearest_in_window(np.array([]), np.array([100.0, 200.0, 300.0]), 50.0)
    assert out.tolist() == [-1, -1, -1] and out.dtype == np.intp


def test_levels_must_be_two_or_more_ascending_and_even():
    h, u = np.array([100.0, 400.0]), np.ones(2)
    for levels, what in ((np.array([100.0]), "at least two"), (np.array([100.0, 100.0]), "ascending"),
                         (np.array([300.0, 100.0]), "ascending"), (np.array([100.0, 200.0, 350.0]), "evenly")):
        with pytest.raises(ValueError, match=f"TUS: .*{what}"):
            bin_ascent(h, u, u, levels, where="TUS")


def test_a_fine_lattice_of_half_a_metre_is_allowed():
    ub, vb = bin_ascent(np.array([0.1, 0.9]), np.array([1.0, 3.0]), np.array([2.0, 4.0]), np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(ub, [1.0, 2.0, 3.0])  # 0.5 has no reading within 0.25: interpolated
    np.testing.assert_allclose(vb, [2.0, 3.0, 4.0])


def test_arrays_must_be_1d_of_one_length():
    levels = np.array([0.0, 250.0])
    with pytest.raises(ValueError, match="1-D arrays of one length"):
        bin_ascent(np.ones((2, 2)), np.ones((2, 2)), np.ones((2, 2)), levels)
    with pytest.raises(ValueError, match="1-D arrays of one length"):
        bin_ascent(np.ones(3), np.ones(2), np.ones(2), levels)


@pytest.mark.parametrize("heights", [[15000.0, 15000.0, 15500.0], [15000.0, 14999.5, 15500.0]])
def test_repeated_or_slightly_falling_heights_are_an_error(heights):
    with pytest.raises(ValueError, match="strictly increasing"):
        bin_ascent(np.array(heights), np.ones(3), np.ones(3), np.array([15000.0, 15250.0]))
