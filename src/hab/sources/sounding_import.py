"""Held sounding files imported into a month folder of the pipeline's sounding layout.

`hab soundings import` reads files a researcher already has (the current UWyo CSV, legacy
TEXT:LIST pages, RadioWinds tables: `hab.sources.uwyo.parse_file` detects which) and writes each
ascent where the pipeline reads it. `plan_import` decides everything first (what to write, what
is already there unchanged, what is skipped and why) and refuses conflicts, naming both files;
`run_import` then writes atomically. Nothing already on disk is overwritten unless asked.
Every ascent of every file is accounted for (`PageSummary`): written, unchanged, rejected with
its reason (a rejected ascent costs that ascent, never the file), or skipped with its reason.
Files may be gzipped (detected by content). A TEXT:LIST page may hold ascents of several
stations: each goes to its station's folder and the summary names every station; with
``--station`` a page that names another station is an error.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from hab.core.config import Station
from hab.sources.soundings import RejectedAscent, SoundingError
from hab.sources.uwyo import parse_file


@dataclass
class ImportPlan:
    """What `plan_import` found: ascents to write, identical ones already there, and notes.

    `writes` holds (source file, target path, canonical frame); `unchanged` the targets that
    already hold exactly that ascent; `rejected` (source file, ``.rejected`` marker path, the
    `RejectedAscent`) the ascents the level QC left unusable (no level or no wind), recorded as
    the month builder records them; `skipped` and `notes` one line each, naming file and ascent,
    for ascents not imported (outside the month or sounding hours) and for ascents written or
    rejected that the pipeline will not read, or that were rejected.
    """

    writes: list[tuple[Path, Path, pd.DataFrame]] = field(default_factory=list)
    rejected: list[tuple[Path, Path, RejectedAscent]] = field(default_factory=list)
    unchanged: list[Path] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    pages: list[PageSummary] = field(default_factory=list)


# Why an ascent of a file is not imported: the key, and its wording in the summary.
SKIP_REASONS = {
    "outside_month": "outside the month",
    "not_sounding_hour": "not at a sounding hour",
    "replaced": "replaced by a later file",
}


@dataclass
class PageSummary:
    """What became of the ascents of one file: every ascent on it is written, unchanged (already
    there), rejected (by `qc.REJECT_REASONS` key) or skipped (by `SKIP_REASONS` key).

    `stations` are the stations of its ascents, in their order; `unusable` counts, by reason, the
    written or unchanged ascents that `qc.assess` says cannot serve the flight layer (the month's
    manifest lists them as rejected), when `plan_import` was given the layer."""

    path: Path
    ascents: int
    stations: list[str] = field(default_factory=list)
    written: int = 0
    unchanged: int = 0
    rejected: Counter[str] = field(default_factory=Counter)
    skipped: Counter[str] = field(default_factory=Counter)
    unusable: Counter[str] = field(default_factory=Counter)

    @property
    def accounted(self) -> int:
        """Ascents written, unchanged, rejected or skipped: `ascents` when none is lost."""
        return self.written + self.unchanged + sum(self.rejected.values()) + sum(self.skipped.values())

    def line(self) -> str:
        """One line: the file, its ascents and stations, and what became of them by reason."""
        from hab.sources.qc import REJECT_REASONS

        def why(counts: Counter[str], words: dict[str, str]) -> str:
            return ", ".join(f"{n} {words.get(k, k)}" for k, n in sorted(counts.items()))

        parts = [f"{self.written} written", f"{self.unchanged} unchanged",
                 f"{sum(self.rejected.values())} rejected" + (f" ({why(self.rejected, REJECT_REASONS)})"
                                                              if self.rejected else ""),
                 f"{sum(self.skipped.values())} skipped" + (f" ({why(self.skipped, SKIP_REASONS)})"
                                                            if self.skipped else "")]
        text = (f"{self.path}: {self.ascents} ascent(s) of {', '.join(self.stations) or 'no station'}: "
                + ", ".join(parts))
        if self.unusable:
            text += (f"; {sum(self.unusable.values())} of those written or unchanged cannot serve the flight layer "
                     f"({why(self.unusable, REJECT_REASONS)}) and will be listed as rejected in the month's manifest")
        return text


def expand_paths(paths: Sequence[str | Path]) -> list[Path]:
    """The files to import: each file as given, each directory's own files (sorted, no hidden ones).

    A path that does not exist, or a directory without any file, is a `SoundingError` naming it.
    """
    out: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith("."))
            if not files:
                raise SoundingError(f"{p}: a directory without any file to import")
            out.extend(files)
        elif p.is_file():
            out.append(p)
        else:
            raise SoundingError(f"{p}: no such file or directory")
    return out


def month_of_folder(out: str | Path) -> str | None:
    """The month YYYY-MM that a folder such as data/raw/soundings/2023-07 is named after, or None."""
    name = Path(out).name
    return name if re.fullmatch(r"\d{4}-(0[1-9]|1[0-2])", name) else None


def plan_import(
    paths: Sequence[str | Path],
    out: str | Path,
    stations: Sequence[Station],
    hours_utc: Sequence[int],
    *,
    station: Station | None = None,
    time: pd.Timestamp | None = None,
    month: str | None = None,
    replace: bool = False,
    layer_m: tuple[float, float] | None = None,
) -> ImportPlan:
    """Parse and check every ascent of `paths` for import into `out`, writing nothing.

    Every file is parsed first (a bad one is an error naming it). An ascent at a time outside
    `month` (default: the month `out` is named after, if any) or at an hour not in `hours_utc`
    is skipped and reported (the pipeline reads only those times), rejected ascents as well.
    Two ascents of one station and time (in two files, or one already in `out` with other
    content) are an error unless `replace` (the later file wins, the file on disk is
    overwritten). ``plan.pages`` says per file what became of each of its ascents; with
    `layer_m` (bottom, top; m) it also counts the written ascents that cannot serve that layer.
    """
    from hab.core.months import parse_month
    from hab.sources import qc, soundings

    out = Path(out)
    month = month or month_of_folder(out)
    bounds = parse_month(month) if month else None
    hours = sorted({int(h) for h in hours_utc})
    known = {s.id for s in stations}
    plan = ImportPlan()
    chosen: dict[Path, tuple[Path, pd.DataFrame]] = {}
    summaries: dict[Path, PageSummary] = {}

    def skip(what: str, t: pd.Timestamp) -> str:
        """The `SKIP_REASONS` key of an ascent at `t` that does not fit (with its line in plan.skipped), or ""."""
        if bounds is not None and not (bounds[0] <= t < bounds[1]):
            plan.skipped.append(f"{what} is outside the month {month} of {out}: not imported")
            return "outside_month"
        if t.hour not in hours or t != t.floor("h"):
            plan.skipped.append(f"{what} is at {t:%H:%M}Z, not a sounding hour of the config "
                                f"({', '.join(f'{h:02d}Z' for h in hours)}): not imported")
            return "not_sounding_hour"
        return ""

    for path in expand_paths(paths):
        rejected: list[RejectedAscent] = []
        frames = parse_file(path, stations, station, time, rejected)
        page = summaries[path] = PageSummary(path, len(frames) + len(rejected))
        plan.pages.append(page)
        for exc in rejected:
            if exc.station is None or exc.time is None:
                raise exc
            what = f"{path}: ascent {exc.station} {exc.time:%Y-%m-%d %HZ}"
            if exc.station not in page.stations:
                page.stations.append(exc.station)
            why = skip(what, exc.time)
            if why:
                page.skipped[why] += 1
                continue
            marker = soundings.rejected_path(out, exc.station, exc.time)
            plan.rejected.append((path, marker, exc))
            page.rejected[exc.reason] += 1
            plan.notes.append(f"{what} rejected ({exc}): recorded as {marker.name}")
        for df in frames:
            st, t = str(df["station"].iloc[0]), pd.Timestamp(df["time"].iloc[0])
            what = f"{path}: ascent {st} {t:%Y-%m-%d %HZ}"
            if st not in page.stations:
                page.stations.append(st)
            why = skip(what, t)
            if why:
                page.skipped[why] += 1
                continue
            target = soundings.ascent_path(out, st, t)
            if target in chosen:
                if not replace:
                    raise SoundingError(f"{st} {t:%Y-%m-%d %HZ} is in both {chosen[target][0]} and {path}: "
                                        "two ascents for one station and time; give --replace to keep the later one")
                summaries[chosen[target][0]].skipped["replaced"] += 1
            chosen[target] = (path, df)
            if st not in known:
                note = f"{what}: station {st} is not in the config's stations, so the pipeline will not read it"
                if note not in plan.notes:
                    plan.notes.append(note)
    for target, (path, df) in chosen.items():
        page = summaries[path]
        if layer_m is not None:
            reason, _ = qc.assess(df, layer_m)
            if reason:
                page.unusable[reason] += 1
        if target.exists():
            same = target.read_text() == soundings.format_csv(df, soundings.COLUMNS)
            if same:
                plan.unchanged.append(target)
                page.unchanged += 1
                continue
            if not replace:
                st, t = str(df["station"].iloc[0]), pd.Timestamp(df["time"].iloc[0])
                raise SoundingError(f"{target} already holds {st} {t:%Y-%m-%d %HZ} with other values than {path}: "
                                    "give --replace to overwrite it")
        plan.writes.append((path, target, df))
        page.written += 1
    return plan


def run_import(plan: ImportPlan) -> list[Path]:
    """Write the planned ascents (each atomically, with its level counts beside it) and the markers
    of the rejected ones (where no ascent is on disk); a `.missing` record of the same ascent is removed."""
    from hab.sources import soundings

    written = []
    for _path, target, df in plan.writes:
        soundings.write_canonical(df, target)
        if "qc" in df.attrs:
            soundings.write_qc(soundings.qc_path(target), df.attrs["qc"])
        target.with_suffix(".missing").unlink(missing_ok=True)
        target.with_suffix(".rejected").unlink(missing_ok=True)
        written.append(target)
    for _path, marker, exc in plan.rejected:
        if not marker.with_suffix(".csv").exists():
            soundings.write_rejected(marker, exc.reason, str(exc), exc.qc)
            marker.with_suffix(".missing").unlink(missing_ok=True)
    return written
