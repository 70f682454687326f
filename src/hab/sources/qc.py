"""Quality control of sounding levels and ascents: one pure function per rule (docs/soundings-qc.md).

Real radiosonde archives hold flawed levels as a matter of course: sentinel values for
"missing", levels reported twice, a height that steps back near the top, the descent after
burst, a wind glitch. A flawed level costs that level, never the ascent; an ascent that is
unusable (no wind at all, no level left, a top below the flight layer, too few levels in it)
is *rejected* with a reason, never the month. Every route (UWyo CSV and legacy pages, Iowa
State, IGRA2, RadioWinds, `hab soundings import`, the offline source) runs these rules through
`hab.sources.soundings.canonical_frame`, in this order:

1. ``sentinel``: a pressure or height that is one of the service's sentinel values
   (`SENTINELS`) or outside its physical range (`PRESSURE_RANGE_HPA`, `HEIGHT_RANGE_M`) means
   "missing": the level is dropped (a level needs both); a sentinel in another field blanks
   that field only;
2. ``incomplete``: a level without pressure, without height, or without any measurement
   (temperature, dewpoint, direction, speed: the below-ground extrapolations) is dropped;
3. ``duplicate``: exact duplicates of an earlier level are merged (dropped);
4. ``descent``: the levels listed after the highest point that all lie below it with a pressure
   not below its own (the descent after burst) are dropped;
5. ``not_rising``: a level whose height does not rise above the last accepted level, or whose
   pressure rises above the last accepted level's, is dropped (equal pressures are kept: at
   0.1 hPa resolution neighbouring high levels share a pressure);
6. ``wind_spike``: a speed that stands out of its neighbours -- above `SPIKE_RATIO` times the
   median speed of the `SPIKE_NEIGHBOURS` wind levels on each side and by more than
   `SPIKE_EXCESS_MS` -- is a glitch, whatever its value: that level's wind is blanked (the level
   stays). Blocks of a few wild levels are found too (the median of 2 x `SPIKE_NEIGHBOURS`
   neighbours ignores them, and each pass leaves out the spikes already found);
7. ``wind_bounds``: a speed below 0 or above `MAX_SPEED_MS`, or a direction outside [0, 360],
   blanks that level's wind (the level stays, with its temperature).

A unit error scales a whole profile: its impossible speeds sit among fast neighbours, inside a
smooth profile that is uniformly too large, so they are no spikes. Two or more out-of-bounds
winds that are not spikes, in over `WRONG_UNIT_SHARE` of the wind levels, are such a unit error
(knots or km/h read as m/s): `canonical_frame` rejects the ascent (``wrong_unit``, a
`RejectedAscent` like any other), never the page or the month. A few wild levels among normal
ones (spikes) cost only those levels' winds.

`LevelQc` counts the levels in, the drops by rule and the winds blanked (``wind_spikes`` of
them by the spike rule). `assess` then decides whether a kept ascent can serve the flight layer.

Errors: `RejectedAscent` (an ascent that is unusable: it costs that ascent) is deliberately not
a `hab.sources.soundings.SoundingError` (content that is not an ascent at all), so an
``except SoundingError`` never swallows a rejection by mistake; both are `ValueError`s, so the
`hab` command prints either without a traceback.

Why one module of ~360 lines: the rules are one ordered sequence (`clean_levels` runs them in the
order above, which docs/soundings-qc.md mirrors), and the ascent outcomes they feed (`assess`,
the reasons, the month's table) are counted with the same names.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from hab.core.errors import DataError

MAX_SPEED_MS = 120.0  # faster than any upper-air wind on record (jet cores reach ~110 m/s)
PRESSURE_RANGE_HPA = (0.0, 1100.0)  # (exclusive, inclusive]
HEIGHT_RANGE_M = (-500.0, 60000.0)  # below the Dead Sea shore, above any balloon burst
MIN_FLIGHT_LEVELS = 3  # wind levels an ascent needs inside the flight layer to be used
WRONG_UNIT_SHARE = 0.05  # more impossible winds than this share (and 2+), no spikes, is a unit error
SPIKE_NEIGHBOURS = 6  # wind levels on each side whose median speed a level is compared with
SPIKE_RATIO = 3.0  # a spike is faster than this many times its neighbours' median ...
SPIKE_EXCESS_MS = 30.0  # ... and faster than it by more than this (m/s): calm layers' gusts are no spikes

# Sentinel values that mean "missing", per service (docs/soundings-qc.md says where each is from).
# UWyo (CSV, TEXT:LIST, RadioWinds tables) leaves missing fields blank; Iowa State writes null
# or bare NaN, and its live bulk responses 9999.9 for the pressure of a wind-only level; IGRA2
# writes -9999 (missing) and -8888 (removed by NOAA's quality control).
SENTINELS: dict[str, tuple[float, ...]] = {
    "uwyo": (),
    "iastate": (9999.9, -9999.0, 99999.0),
    "igra2": (-9999.0, -8888.0),
}

LEVEL_RULES = ("sentinel", "incomplete", "duplicate", "descent", "not_rising")
WIND_RULES = ("wind_spike", "wind_bounds")
_MEASURED = ("temperature_c", "dewpoint_c", "direction_deg", "speed")
_COLUMNS = ("pressure_hpa", "height_m", "temperature_c", "dewpoint_c", "direction_deg", "speed")

# Why an ascent is rejected: the key recorded in the manifest, and its wording in the summary.
REJECT_REASONS = {
    "no_levels": "no usable level",
    "no_wind": "no wind",
    "top_below_layer": "top below the flight layer",
    "few_layer_levels": "too few levels in the flight layer",
    "wrong_unit": "wrong wind unit",
    "truncated": "cut short in its file",
    "invalid": "invalid ascent",
}

Levels = dict[str, NDArray[np.float64]]


@dataclass
class LevelQc:
    """What the level rules did to one ascent: levels in, levels dropped by rule, winds blanked
    (all of them; `wind_spikes` of them by the spike rule).

    `unit_suspects` (not a manifest field) counts the out-of-bounds winds that are no spikes:
    what `wrong_unit` weighs."""

    levels_in: int
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(LEVEL_RULES, 0))
    winds_blanked: int = 0
    wind_spikes: int = 0
    unit_suspects: int = 0

    @property
    def levels_kept(self) -> int:
        """Levels left after every rule."""
        return self.levels_in - sum(self.dropped.values())

    def as_row(self) -> dict[str, int]:
        """The manifest's QC fields: levels_in, levels_kept, dropped_<rule>, winds_blanked, wind_spikes."""
        row = {"levels_in": self.levels_in, "levels_kept": self.levels_kept}
        row.update({f"dropped_{r}": self.dropped[r] for r in LEVEL_RULES})
        row["winds_blanked"] = self.winds_blanked
        row["wind_spikes"] = self.wind_spikes
        return row


class RejectedAscent(DataError):
    """An ascent that cannot be used; `reason` is a key of `REJECT_REASONS`, the message says why.

    `station` and `time` (nominal, UTC) name the ascent when known. Not a `SoundingError` (see
    the module docstring): every caller that catches one catches the other explicitly."""

    def __init__(self, reason: str, message: str, qc: LevelQc | None = None, station: str | None = None,
                 time: pd.Timestamp | None = None) -> None:
        super().__init__(message)
        self.reason = reason
        self.qc = qc
        self.station = station
        self.time = time


# --- the rules: each takes the levels and returns the mask of levels it keeps -----------------


def sentinel_values(lv: Levels, sentinels: Sequence[float]) -> Levels:
    """The levels with every sentinel value, and every pressure (hPa) or height (m) outside its
    physical range, replaced by NaN."""
    out = {}
    for col, x in lv.items():
        bad = np.isin(x, np.asarray(sentinels, dtype=float)) if len(sentinels) else np.zeros(x.size, dtype=bool)
        with np.errstate(invalid="ignore"):
            if col == "pressure_hpa":
                bad |= (x <= PRESSURE_RANGE_HPA[0]) | (x > PRESSURE_RANGE_HPA[1])
            elif col == "height_m":
                bad |= (x < HEIGHT_RANGE_M[0]) | (x > HEIGHT_RANGE_M[1])
        out[col] = np.where(bad, np.nan, x)
    return out


def keep_not_sentinel(before: Levels, after: Levels) -> NDArray[np.bool_]:
    """Keep the levels whose pressure and height were not turned missing by `sentinel_values`."""
    lost = np.zeros(before["height_m"].size, dtype=bool)
    for col in ("pressure_hpa", "height_m"):
        lost |= ~np.isnan(before[col]) & np.isnan(after[col])
    return ~lost


def keep_complete(lv: Levels) -> NDArray[np.bool_]:
    """Keep the levels with a pressure, a height and at least one measurement."""
    measured = np.zeros(lv["height_m"].size, dtype=bool)
    for col in _MEASURED:
        measured |= ~np.isnan(lv[col])
    return measured & ~np.isnan(lv["height_m"]) & ~np.isnan(lv["pressure_hpa"])


def keep_first_of_duplicates(lv: Levels) -> NDArray[np.bool_]:
    """Keep the first of identical levels (NaN equal to NaN)."""
    keep = np.ones(lv["height_m"].size, dtype=bool)
    if keep.size < 2:
        return keep
    table = np.column_stack([np.nan_to_num(lv[c], nan=np.inf) for c in _COLUMNS])
    _, first = np.unique(table, axis=0, return_index=True)
    keep[:] = False
    keep[first] = True
    return keep


def keep_before_descent(lv: Levels) -> NDArray[np.bool_]:
    """Drop the levels listed after the highest one when all of them lie below it (m) at a
    pressure not below its own (hPa): the balloon's descent after burst."""
    h, p = lv["height_m"], lv["pressure_hpa"]
    keep = np.ones(h.size, dtype=bool)
    if h.size < 2:
        return keep
    top = int(np.argmax(h))
    tail = slice(top + 1, None)
    if top + 1 < h.size and (h[tail] < h[top]).all() and (p[tail] >= p[top]).all():
        keep[tail] = False
    return keep


def keep_rising(lv: Levels) -> NDArray[np.bool_]:
    """Keep a level only if its height (m) rises above the last kept level and its pressure (hPa)
    does not rise above that level's."""
    h, p = lv["height_m"], lv["pressure_hpa"]
    keep = np.ones(h.size, dtype=bool)
    if h.size < 2 or ((np.diff(h) > 0).all() and (np.diff(p) <= 0).all()):
        return keep
    last = 0
    for i in range(1, h.size):
        if h[i] > h[last] and p[i] <= p[last]:
            last = i
        else:
            keep[i] = False
    return keep


def wind_out_of_bounds(speed_ms: NDArray[np.float64], direction_deg: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Levels whose wind is physically impossible: speed (m/s) < 0 or > MAX_SPEED_MS, direction
    (deg) outside [0, 360]."""
    with np.errstate(invalid="ignore"):
        return (speed_ms < 0) | (speed_ms > MAX_SPEED_MS) | (direction_deg < 0) | (direction_deg > 360)


def wind_spikes(speed_ms: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Levels whose speed (m/s) stands out of its neighbours: above `SPIKE_RATIO` times the median
    of the `SPIKE_NEIGHBOURS` valid speeds on each side (the level itself left out) and above it by
    more than `SPIKE_EXCESS_MS`. Repeated, leaving the spikes found out of the medians, until no
    new one is found. NaN speeds are no spikes and no neighbours."""
    spikes = np.zeros(speed_ms.size, dtype=bool)
    valid = np.flatnonzero(np.isfinite(speed_ms) & (speed_ms >= 0))
    if valid.size < 2 or speed_ms[valid].max() <= SPIKE_EXCESS_MS:
        return spikes
    k = SPIKE_NEIGHBOURS
    s = speed_ms[valid]
    flagged = np.zeros(s.size, dtype=bool)
    while True:
        padded = np.concatenate([np.full(k, np.nan), np.where(flagged, np.nan, s), np.full(k, np.nan)])
        windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * k + 1).copy()
        windows[:, k] = np.nan  # the level itself is no neighbour of its own
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a level without any neighbour left
            median = np.nanmedian(windows, axis=1)
            new = ~flagged & (s > SPIKE_RATIO * median) & (s - median > SPIKE_EXCESS_MS)
        if not new.any():
            break
        flagged |= new
    spikes[valid[flagged]] = True
    return spikes


def wrong_unit(report: LevelQc, winds: int) -> str:
    """Why the winds of an ascent look like a wrong unit, or "" when they do not.

    `winds` is the number of levels left with a wind. Two or more out-of-bounds winds that are
    no spikes (`LevelQc.unit_suspects`), in over `WRONG_UNIT_SHARE` of the levels that had a
    wind, scale a whole profile (knots or km/h read as m/s)."""
    n, total = report.unit_suspects, winds + report.unit_suspects
    if n >= 2 and n > WRONG_UNIT_SHARE * total:
        return (f"{n} of {total} wind levels are faster than any upper-air wind (> {MAX_SPEED_MS:g} m/s) or "
                "point outside [0, 360] deg among neighbours as fast: the whole profile looks scaled, a wrong unit "
                "(knots or km/h read as m/s)?")
    return ""


# --- all rules, in order ----------------------------------------------------------------------


def _select(lv: Levels, keep: NDArray[np.bool_]) -> Levels:
    return {k: v[keep] for k, v in lv.items()}


def clean_levels(lv: Levels, sentinels: Sequence[float] = (), speed_factor: float = 1.0) -> tuple[Levels, LevelQc]:
    """Apply every level rule to the levels of one ascent (columns of `_COLUMNS`, float arrays).

    `speed_factor` converts the given speeds to m/s for the wind bounds (1 for m/s, the knot
    in m/s for knots); the speeds themselves are returned unconverted. Returns the kept levels
    in their order and the counts.
    """
    qc = LevelQc(levels_in=int(lv["height_m"].size))
    after = sentinel_values(lv, sentinels)
    keep = keep_not_sentinel(lv, after)
    qc.dropped["sentinel"] = int((~keep).sum())
    lv = _select(after, keep)
    for rule, mask in (("incomplete", keep_complete), ("duplicate", keep_first_of_duplicates),
                       ("descent", keep_before_descent), ("not_rising", keep_rising)):
        keep = mask(lv)
        qc.dropped[rule] = int((~keep).sum())
        lv = _select(lv, keep)
    speed_ms = lv["speed"] * speed_factor
    spikes = wind_spikes(speed_ms)
    bounds = wind_out_of_bounds(speed_ms, lv["direction_deg"])
    bad = spikes | bounds
    if bad.any():
        lv = dict(lv)
        lv["speed"] = np.where(bad, np.nan, lv["speed"])
        lv["direction_deg"] = np.where(bad, np.nan, lv["direction_deg"])
    qc.winds_blanked = int(bad.sum())
    qc.wind_spikes = int(spikes.sum())
    qc.unit_suspects = int((bounds & ~spikes).sum())
    return lv, qc


# --- the ascent ---------------------------------------------------------------------------------


def assess(frame: pd.DataFrame, layer_m: tuple[float, float]) -> tuple[str, str]:
    """Whether a canonical ascent can serve the flight layer `layer_m` (bottom, top; m).

    Returns ``("", "")`` when it can, else a key of `REJECT_REASONS` and a sentence: no level
    with a wind; the highest wind level below the layer's bottom; fewer than `MIN_FLIGHT_LEVELS`
    wind levels inside the layer.
    """
    h = frame["height_m"].to_numpy(dtype=float)
    wind = ~np.isnan(frame["u_ms"].to_numpy(dtype=float))
    if not wind.any():
        return "no_wind", f"no level with a wind (of {h.size} levels)"
    top = float(h[wind].max())
    lo, hi = layer_m
    if top < lo:
        return "top_below_layer", f"highest wind level {top:.0f} m is below the flight layer ({lo:.0f}-{hi:.0f} m)"
    n = int((wind & (h >= lo) & (h <= hi)).sum())
    if n < MIN_FLIGHT_LEVELS:
        return "few_layer_levels", (f"{n} wind level(s) in the flight layer ({lo:.0f}-{hi:.0f} m); "
                                    f"at least {MIN_FLIGHT_LEVELS} needed")
    return "", ""


# --- the month's QC table -------------------------------------------------------------------------

TABLE_COLUMNS = [
    "month", "station", "ascents", "ok", "ok_with_drops", "rejected", "missing", "usable_share",
    *(f"rejected_{r}" for r in REJECT_REASONS), "levels_in", "levels_kept",
    *(f"dropped_{r}" for r in LEVEL_RULES), "winds_blanked", "wind_spikes", "median_top_m",
]


def station_table(manifest: pd.DataFrame, month: str) -> pd.DataFrame:
    """One row per station of a month's manifest (`hab.sources.soundings.read_manifest`), in its order.

    Ascents ok (all of them; ``ok_with_drops`` those that lost a level), rejected (also by reason)
    and missing; ``usable_share`` = ok / ascents; the levels in and kept and the drops by rule,
    summed over the ascents that were read (ok and rejected); the median top height (m) of the
    ok ascents.
    """
    rows = []
    for station, g in manifest.groupby("station", sort=False):
        ok = g["status"] == "ok"
        rejected = g["status"] == "rejected"
        row = {"month": month, "station": station, "ascents": len(g), "ok": int(ok.sum()),
               "ok_with_drops": int((ok & (g["levels_kept"] < g["levels_in"])).sum()),
               "rejected": int(rejected.sum()), "missing": int((g["status"] == "missing").sum()),
               "usable_share": float(ok.mean()) if len(g) else float("nan")}
        row.update({f"rejected_{r}": int((rejected & (g["reason"] == r)).sum()) for r in REJECT_REASONS})
        for col in ("levels_in", "levels_kept", *(f"dropped_{r}" for r in LEVEL_RULES), "winds_blanked", "wind_spikes"):
            row[col] = int(g[col].sum()) if col in g else 0  # wind_spikes: none in a manifest from before the rule
        row["median_top_m"] = float(g.loc[ok, "top_height_m"].median()) if ok.any() else float("nan")
        rows.append(row)
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)
