"""The canonical sounding: one ascent as a validated DataFrame and as a CSV file.

Every source (UWyo download, Iowa State, IGRA2, the offline simulation, imported legacy pages
and RadioWinds tables) ends in `canonical_frame`, so one set of rules decides what a valid ascent is:

- the level quality control of `hab.sources.qc` (docs/soundings-qc.md): sentinels, incomplete,
  duplicate, descending and non-rising levels are dropped and counted by rule, wind spikes and
  impossible winds blanked; the counts ride along as ``frame.attrs["qc"]`` (a `LevelQc`);
- an ascent left without any level or without any wind, or whose whole profile is scaled by a
  wrong unit, is a `RejectedAscent` (recorded as ``.rejected``); an ascent that is not one at
  all (a field that is not a number, knots that are really m/s) a `SoundingError` (the two are
  siblings: `hab.core.errors`); a body that is not the service's format at all is a
  `ServiceFormatError`, the one kind that stops a month;
- winds are converted to m/s (1 knot = 0.514444 m/s); `u = -speed sin(dir)`,
  `v = -speed cos(dir)` (meteorological direction, the wind blows FROM `dir`);
- for sources labelled knots, decimal fractions in most speeds are an error (UWyo and
  RadioWinds tables give knots as whole numbers, so fractional values are m/s mislabelled as
  knots).

`validate` stays strict on the result and on every file read back: heights strictly increase,
pressure never rises with height, no speed above `MAX_SPEED_MS`.

See docs/formats.md for the file layout.

Why one module of ~440 lines: the canonical frame, its checks and the manifest are the contract
every sounding service writes to; each service module (uwyo, iastate, igra2, offline) imports it.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from hab.core.config import Station
from hab.core.errors import DataError
from hab.core.io import atomic_path, check_file_not_cut, check_not_cut, write_text_atomic
from hab.sources import qc
from hab.sources.qc import MAX_SPEED_MS, RejectedAscent
from hab.sources.stations import UNKNOWN_WMO

KNOT_MS = 0.514444  # m/s per knot (1852 m / 3600 s)
TIME_FORMAT = "%Y-%m-%dT%H:%M:%S"  # ISO 8601, UTC (tz-naive)

COLUMNS = [
    "time", "launch_time", "station", "wmo", "latitude", "longitude", "pressure_hpa",
    "height_m", "direction_deg", "speed_ms", "u_ms", "v_ms", "temperature_c", "dewpoint_c",
]
LEVEL_COLUMNS = ["pressure_hpa", "height_m", "temperature_c", "dewpoint_c", "direction_deg", "speed"]
BASE_MANIFEST_COLUMNS = ["station", "wmo", "time", "status", "rows", "top_height_m", "file"]
QC_COLUMNS = ["levels_in", "levels_kept", *(f"dropped_{r}" for r in qc.LEVEL_RULES), "winds_blanked", "wind_spikes",
              "reason"]
MANIFEST_COLUMNS = [*BASE_MANIFEST_COLUMNS, *QC_COLUMNS]
STATUSES = ("ok", "rejected", "missing")

__all__ = ["RejectedAscent", "MAX_SPEED_MS"]  # re-exported: callers catch and compare them here


class SoundingError(DataError):
    """An ascent or page that is not valid (the message names the file or station and time).

    Not the parent of `RejectedAscent` (a valid ascent that cannot be used): see `hab.core.errors`."""


class ServiceFormatError(SoundingError):
    """A body that is not the service's format at all (an HTML page where JSON or CSV was expected):
    systematic, so it stops the month (the message names the request)."""


class NoSounding(Exception):
    """The source has no ascent for this station and time; `reason` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def wind_components(speed_ms: np.ndarray, direction_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) in m/s, positive toward east and north, of a wind blowing FROM `direction_deg`."""
    rad = np.deg2rad(direction_deg)
    return -speed_ms * np.sin(rad), -speed_ms * np.cos(rad)


def _numeric(levels: pd.DataFrame | dict, source: str) -> dict[str, np.ndarray]:
    """The level columns as float64 arrays; a non-numeric field is an error naming column and row."""
    n = len(next(iter(levels.values()))) if isinstance(levels, dict) else len(levels)
    out = {}
    for col in LEVEL_COLUMNS:
        if col not in levels:
            out[col] = np.full(n, np.nan)
            continue
        raw = levels[col]
        if not isinstance(raw, list):
            raw = np.asarray(raw)
            if raw.dtype.kind in "fiu":
                out[col] = raw.astype(float)
                continue
        if isinstance(raw, list):
            try:  # fast path: numbers and numeric strings, "" or None = missing (a numeric 0 is a value)
                out[col] = np.array(["nan" if x is None or x == "" else x for x in raw], dtype=float)
                continue
            except (ValueError, TypeError, AttributeError):
                pass
        values = np.full(n, np.nan)
        for i, x in enumerate(raw):
            if x is None or (isinstance(x, float) and np.isnan(x)):
                continue
            text = str(x).strip()
            if text:
                try:
                    values[i] = float(text)
                except ValueError:
                    raise SoundingError(f"{source}: non-numeric {col} {text!r} in data row {i + 1}") from None
        out[col] = values
    return out


def station_frame(
    levels: pd.DataFrame | dict,
    station: Station,
    time: pd.Timestamp,
    speed_unit: str,
    source: str,
    latitude: float | None = None,
    longitude: float | None = None,
    launch_time: pd.Timestamp | None = None,
    sentinels: tuple[float, ...] = (),
) -> pd.DataFrame:
    """`canonical_frame` of a configured station's ascent: its id and WMO number (none when
    unknown), and its coordinates (deg) unless the sounding reports its own."""
    return canonical_frame(
        levels,
        station=station.id,
        wmo=None if station.wmo == UNKNOWN_WMO else station.wmo,
        latitude=station.lat if latitude is None else latitude,
        longitude=station.lon if longitude is None else longitude,
        time=pd.Timestamp(time),
        launch_time=launch_time,
        speed_unit=speed_unit,
        source=source,
        sentinels=sentinels,
    )


def canonical_frame(
    levels: pd.DataFrame | dict,
    *,
    station: str,
    wmo: int | None,
    latitude: float,
    longitude: float,
    time: pd.Timestamp,
    launch_time: pd.Timestamp | None,
    speed_unit: str,
    source: str,
    sentinels: tuple[float, ...] = (),
) -> pd.DataFrame:
    """Build the validated canonical ascent from the levels of one sounding, after level QC.

    `levels` (a DataFrame or a mapping of equal-length arrays) has the columns
    `LEVEL_COLUMNS` (hPa, m, deg C, deg C, deg, speed in `speed_unit`: ``"m/s"`` or
    ``"knot"``), numbers or numeric strings (blank = missing); absent columns are missing.
    `sentinels` are the service's values for "missing" (`hab.sources.qc.SENTINELS`). `time`
    is the nominal UTC time; `source` names the file or request in errors. The level counts of
    `hab.sources.qc.clean_levels` are in ``frame.attrs["qc"]``; `RejectedAscent` when no level
    or no wind is left.
    """
    if speed_unit not in ("m/s", "knot"):
        raise SoundingError(f"{source}: unknown wind speed unit {speed_unit!r} (expected m/s or knot)")
    lv, report = qc.clean_levels(_numeric(levels, source), sentinels, KNOT_MS if speed_unit == "knot" else 1.0)
    n = lv["height_m"].size
    if n == 0:
        raise RejectedAscent("no_levels", f"{source}: no usable level (of {report.levels_in})", report,
                             station, pd.Timestamp(time))
    winds = int((~np.isnan(lv["speed"]) & ~np.isnan(lv["direction_deg"])).sum())
    unit = qc.wrong_unit(report, winds)
    if unit:
        raise RejectedAscent("wrong_unit", f"{source}: {unit}", report, station, pd.Timestamp(time))
    if winds == 0:
        raise RejectedAscent("no_wind", f"{source}: no level with a wind (direction and speed) of {n} levels", report,
                             station, pd.Timestamp(time))
    speed = lv["speed"]
    if speed_unit == "knot":
        given = speed[~np.isnan(speed)]
        if given.size and np.mean(given != np.round(given)) > 0.5:
            raise SoundingError(
                f"{source}: wind speeds labelled knots have decimal fractions "
                f"(e.g. {given[given != np.round(given)][0]}); UWyo knots are whole numbers, "
                "so these look like m/s mislabelled as knots"
            )
        speed = speed * KNOT_MS
    u, v = wind_components(speed, lv["direction_deg"])
    frame = pd.DataFrame({
        "time": np.full(n, np.datetime64(pd.Timestamp(time), "ns")),
        "launch_time": np.full(n, np.datetime64(pd.Timestamp(launch_time) if launch_time is not None else "NaT", "ns")),
        "station": pd.array([station] * n, dtype="str"),
        "wmo": pd.array([wmo] * n, dtype="Int64"),
        "latitude": np.full(n, float(latitude)),
        "longitude": np.full(n, float(longitude)),
        "pressure_hpa": lv["pressure_hpa"],
        "height_m": lv["height_m"],
        "direction_deg": lv["direction_deg"],
        "speed_ms": speed,
        "u_ms": u,
        "v_ms": v,
        "temperature_c": lv["temperature_c"],
        "dewpoint_c": lv["dewpoint_c"],
    })
    validate(frame, source)
    frame.attrs["qc"] = report
    return frame


def validate(df: pd.DataFrame, source: str) -> None:
    """Check a canonical ascent; a `SoundingError` names `source` and the offending row or field."""
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise SoundingError(f"{source}: missing column(s) {missing}")
    if len(df) == 0:
        raise SoundingError(f"{source}: no data rows (empty or header-only)")
    p = df["pressure_hpa"].to_numpy(dtype=float)
    h = df["height_m"].to_numpy(dtype=float)
    for col, x in (("pressure_hpa", p), ("height_m", h)):
        if np.isnan(x).any():
            raise SoundingError(f"{source}: {col} missing in data row {int(np.flatnonzero(np.isnan(x))[0]) + 1}")
    lo, hi = qc.PRESSURE_RANGE_HPA
    if (p <= lo).any() or (p > hi).any():
        raise SoundingError(f"{source}: pressure_hpa outside ({lo:g}, {hi:g}] hPa: {p[(p <= lo) | (p > hi)][0]}")
    steps = np.diff(h)
    if (steps <= 0).any():
        i = int(np.flatnonzero(steps <= 0)[0])
        kind = "duplicated" if steps[i] == 0 else "decreasing"
        raise SoundingError(
            f"{source}: {kind} height_m at data rows {i + 1}-{i + 2} ({h[i]:g} m then {h[i + 1]:g} m); "
            "heights of an ascent must strictly increase"
        )
    rising = np.diff(p) > 0
    if rising.any():
        i = int(np.flatnonzero(rising)[0])
        raise SoundingError(
            f"{source}: pressure_hpa rises with height at data rows {i + 1}-{i + 2} ({p[i]:g} hPa at {h[i]:g} m, "
            f"then {p[i + 1]:g} hPa at {h[i + 1]:g} m); pressure cannot increase upward (mixed-up rows or columns?)"
        )
    s = df["speed_ms"].to_numpy(dtype=float)
    with np.errstate(invalid="ignore"):
        if (s < 0).any():
            raise SoundingError(f"{source}: negative speed_ms {s[s < 0][0]:g}")
        if (s > MAX_SPEED_MS).any():
            i = int(np.nanargmax(s))
            raise SoundingError(
                f"{source}: speed_ms {s[i]:g} m/s at {h[i]:g} m is faster than any upper-air wind "
                f"(> {MAX_SPEED_MS:g} m/s): wrong unit (knots or km/h read as m/s)?"
            )
        d = df["direction_deg"].to_numpy(dtype=float)
        if ((d < 0) | (d > 360)).any():
            raise SoundingError(f"{source}: direction_deg outside [0, 360]: {d[(d < 0) | (d > 360)][0]:g}")
        u, v = wind_components(s, d)
        bad = np.abs(u - df["u_ms"].to_numpy(dtype=float)) > 0.05
        bad |= np.abs(v - df["v_ms"].to_numpy(dtype=float)) > 0.05
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise SoundingError(
            f"{source}: u_ms/v_ms in data row {i + 1} disagree with speed_ms/direction_deg "
            "(u = -speed sin(dir), v = -speed cos(dir)); mixed units?"
        )


def _format_column(values: pd.Series) -> list[str]:
    """CSV fields of one column: numbers with 7 significant digits, times ISO 8601, missing empty."""
    kind = values.dtype.kind
    if kind == "M":  # numpy's ISO form at second resolution is TIME_FORMAT
        text = np.datetime_as_string(values.to_numpy().astype("datetime64[s]"), unit="s")
        return ["" if t == "NaT" else t for t in text.tolist()]
    if kind == "f":
        return ["" if x != x else f"{x:.7g}" for x in values.to_numpy().tolist()]
    if values.nunique(dropna=False) == 1:  # station, wmo: one value per ascent
        x = values.iloc[0]
        return [("" if pd.isna(x) else str(x))] * len(values)
    return ["" if pd.isna(x) else str(x) for x in values]


def format_csv(df: pd.DataFrame, columns: list[str]) -> str:
    """`df[columns]` as CSV text (header, "\n" line ends). Faster than `to_csv` for many small files."""
    cols = [_format_column(df[c]) for c in columns]
    lines = [",".join(columns)]
    lines.extend(",".join(row) for row in zip(*cols))
    return "\n".join(lines) + "\n"


def write_canonical(df: pd.DataFrame, path: str | Path) -> None:
    """Validate and write a canonical ascent to `path` atomically (never a partial file)."""
    validate(df, str(path))
    text = format_csv(df, COLUMNS)
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def read_canonical(path: str | Path) -> pd.DataFrame:
    """Read and validate a canonical ascent CSV (times tz-naive UTC, numbers float64); a file cut
    short inside its last line (`hab.core.io.check_not_cut`) is a `SoundingError` naming it."""
    path = Path(path)
    try:
        text = path.read_text()
        check_not_cut(text, path, "canonical sounding")
    except DataError as exc:
        raise SoundingError(f"{exc}; delete it to fetch or import the ascent again") from None
    try:
        df = pd.read_csv(io.StringIO(text), dtype={"station": str, "wmo": "Int64"}, keep_default_na=True)
    except pd.errors.EmptyDataError:
        raise SoundingError(f"{path}: empty file") from None
    except (ValueError, pd.errors.ParserError) as exc:
        raise SoundingError(f"{path}: not a canonical sounding CSV ({exc})") from None
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise SoundingError(f"{path}: missing column(s) {missing}")
    for col in ("time", "launch_time"):
        df[col] = pd.to_datetime(df[col], format=TIME_FORMAT, errors="coerce")
    if df["time"].isna().any():
        raise SoundingError(f"{path}: bad or missing time")
    numeric = [c for c in COLUMNS if c not in ("time", "launch_time", "station", "wmo")]
    for col in numeric:
        if df[col].dtype.kind not in "fiu":
            values = pd.to_numeric(df[col], errors="coerce")
            bad = values.isna() & df[col].notna()
            if bad.any():
                i = int(np.flatnonzero(bad.to_numpy())[0])
                raise SoundingError(f"{path}: non-numeric {col} {df[col].iloc[i]!r} in data row {i + 1}")
            df[col] = values
        df[col] = df[col].astype(float)
    validate(df, str(path))
    return df[COLUMNS]


def ascent_stem(time: pd.Timestamp) -> str:
    """File stem of an ascent: its nominal time as YYYYMMDDHH."""
    return pd.Timestamp(time).strftime("%Y%m%d%H")


def ascent_path(month_dir: str | Path, station: str, time: pd.Timestamp) -> Path:
    """`{month_dir}/{station}/{YYYYMMDDHH}.csv`."""
    return Path(month_dir) / station / f"{ascent_stem(time)}.csv"


def missing_path(month_dir: str | Path, station: str, time: pd.Timestamp) -> Path:
    """`{month_dir}/{station}/{YYYYMMDDHH}.missing` (a one-line reason)."""
    return Path(month_dir) / station / f"{ascent_stem(time)}.missing"


def write_missing(path: str | Path, reason: str) -> None:
    """Record a missing ascent with its reason (one line, atomic)."""
    write_text_atomic(path, " ".join(reason.split()) + "\n")


def rejected_path(month_dir: str | Path, station: str, time: pd.Timestamp) -> Path:
    """`{month_dir}/{station}/{YYYYMMDDHH}.rejected` (reason key, sentence and level counts)."""
    return Path(month_dir) / station / f"{ascent_stem(time)}.rejected"


def qc_path(csv_path: str | Path) -> Path:
    """The level counts beside a written ascent: `{YYYYMMDDHH}.qc.json`."""
    return Path(csv_path).with_suffix(".qc.json")


def write_rejected(path: str | Path, reason: str, message: str, report: qc.LevelQc | None) -> None:
    """Record a rejected ascent (atomic JSON): its `qc.REJECT_REASONS` key, the sentence, the level counts."""
    data = {"reason": reason, "message": " ".join(message.split()),
            "qc": report.as_row() if report is not None else None}
    write_text_atomic(path, json.dumps(data, sort_keys=True) + "\n")


def read_rejected(path: str | Path) -> tuple[str, str, dict | None]:
    """(reason key, sentence, level counts or None) of a `.rejected` marker."""
    try:
        data = json.loads(Path(path).read_text())
        return str(data["reason"]), str(data["message"]), data.get("qc")
    except (ValueError, KeyError, TypeError) as exc:
        raise SoundingError(f"{path}: not a rejected-ascent marker ({exc}); delete it to fetch the ascent again") from None


def write_qc(path: str | Path, report: qc.LevelQc) -> None:
    """Write the level counts of a written ascent beside it (atomic JSON)."""
    write_text_atomic(path, json.dumps(report.as_row(), sort_keys=True) + "\n")


def read_qc(path: str | Path) -> dict | None:
    """The level counts beside an ascent, or None when it has none (written before level QC)."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        return {k: int(v) for k, v in json.loads(path.read_text()).items()}
    except (ValueError, AttributeError) as exc:
        raise SoundingError(f"{path}: not a level-count file ({exc})") from None


def with_qc_columns(manifest: pd.DataFrame) -> pd.DataFrame:
    """The manifest with the QC columns a manifest written before level QC lacks (levels = rows)."""
    out = manifest.copy()
    for col in QC_COLUMNS:
        if col not in out.columns:
            if col in ("levels_in", "levels_kept"):
                out[col] = out["rows"]
            else:
                out[col] = "" if col == "reason" else 0
    out["reason"] = out["reason"].fillna("").astype(str)
    return out


def write_manifest(manifest: pd.DataFrame, path: str | Path) -> None:
    """Write the month's manifest (columns `MANIFEST_COLUMNS`) atomically."""
    full = with_qc_columns(manifest)
    text = format_csv(full.assign(time=pd.to_datetime(full["time"])), MANIFEST_COLUMNS)
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def read_manifest(path: str | Path) -> pd.DataFrame:
    """Read a month's manifest: station, wmo, time, status (ok | rejected | missing), rows,
    top_height_m, file, and the QC columns (filled in for a manifest written before them)."""
    path = Path(path)
    try:
        check_file_not_cut(path, "manifest")
    except DataError as exc:
        raise SoundingError(f"{exc}; delete it to rebuild the month's manifest") from None
    df = pd.read_csv(path, dtype={"station": str, "wmo": "Int64", "status": str, "file": str, "reason": str},
                     keep_default_na=False, na_values={"top_height_m": [""], "wmo": [""]})
    missing = [c for c in BASE_MANIFEST_COLUMNS if c not in df.columns]
    if missing:
        raise SoundingError(f"{path}: missing column(s) {missing}")
    df["time"] = pd.to_datetime(df["time"], format=TIME_FORMAT)
    bad = ~df["status"].isin(STATUSES)
    if bad.any():
        raise SoundingError(f"{path}: bad status {df['status'][bad].iloc[0]!r}")
    return with_qc_columns(df)


def relpath(path: Path, start: Path) -> str:
    """`path` relative to `start`, with forward slashes (for manifests)."""
    return Path(os.path.relpath(path, start)).as_posix()
