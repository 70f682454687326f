"""Zarr I/O of the wind cubes (layout in docs/formats.md): atomic writes, validated reads."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
import xarray as xr

from hab.core.io import atomic_path

CubeKind = Literal["synthetic", "forecast"]

DIMS: dict[str, tuple[str, ...]] = {
    "synthetic": ("time", "altitude", "latitude", "longitude"),
    "forecast": ("time", "level", "latitude", "longitude"),
}
VARIABLES: dict[str, tuple[str, ...]] = {"synthetic": ("u", "v"), "forecast": ("u", "v", "altitude")}
REQUIRED_ATTRS = ("source", "stations_used", "filled_from_previous", "timewarp_hours", "config_hash")
_TIME_ENCODING = {"units": "seconds since 1970-01-01T00:00:00", "dtype": "int64"}
# Zarr format 3 (zarr-python >= 3 reads and writes it; zarr 2 readers cannot), written explicitly.
ZARR_FORMAT = 3
# Byte shuffle + zstd (in Blosc, a standard Zarr v3 codec): lossless, 25-27 % smaller float32 cubes
# than zarr's default zstd alone (measured in docs/formats.md).
_COMPRESSOR = {"cname": "zstd", "clevel": 5, "shuffle": "shuffle"}


class CubeLayoutError(ValueError):
    """A wind cube that does not have the documented layout."""


def cube_kind(ds: xr.Dataset, where: str = "cube") -> CubeKind:
    """`synthetic` or `forecast`, from the dims of `u` (CubeLayoutError if neither)."""
    if "u" not in ds.data_vars:
        raise CubeLayoutError(f"{where}: missing variable 'u'")
    dims = tuple(ds["u"].dims)
    for kind, want in DIMS.items():
        if dims == want:
            return kind  # type: ignore[return-value]
    raise CubeLayoutError(f"{where}: variable 'u' has dims {dims}; expected {DIMS['synthetic']} or {DIMS['forecast']}")


def validate_cube(ds: xr.Dataset, where: str = "cube", kind: CubeKind | None = None) -> CubeKind:
    """Check the documented layout; CubeLayoutError naming `where` and what is missing or wrong."""
    found = cube_kind(ds, where)
    if kind is not None and found != kind:
        raise CubeLayoutError(f"{where}: is a {found} cube, expected a {kind} cube")
    dims = DIMS[found]
    for name in VARIABLES[found]:
        if name not in ds.data_vars:
            raise CubeLayoutError(f"{where}: missing variable {name!r}")
        if tuple(ds[name].dims) != dims:
            raise CubeLayoutError(f"{where}: variable {name!r} has dims {tuple(ds[name].dims)}, expected {dims}")
        if ds[name].dtype != np.float32:
            raise CubeLayoutError(f"{where}: variable {name!r} is {ds[name].dtype}, expected float32")
        if "units" not in ds[name].attrs:
            raise CubeLayoutError(f"{where}: variable {name!r} has no 'units' attribute")
    for name in (*dims, "real_time"):
        if name not in ds.coords:
            raise CubeLayoutError(f"{where}: missing coordinate {name!r}")
    if tuple(ds["real_time"].dims) != ("time",):
        raise CubeLayoutError(f"{where}: coordinate 'real_time' must be on dim 'time'")
    for name in dims[1:]:
        if "units" not in ds[name].attrs:
            raise CubeLayoutError(f"{where}: coordinate {name!r} has no 'units' attribute")
    for name in ("time", "latitude", "longitude"):
        index = pd.Index(ds[name].values)
        if not (index.is_monotonic_increasing and index.is_unique):
            raise CubeLayoutError(f"{where}: coordinate {name!r} is not strictly ascending")
    vertical = ds["altitude"].values if found == "synthetic" else -ds["level"].values.astype(float)
    if vertical.size > 1 and not np.all(np.diff(vertical) > 0):
        what = "altitude ascending" if found == "synthetic" else "level by decreasing pressure"
        raise CubeLayoutError(f"{where}: vertical coordinate must be {what}")
    missing = [a for a in REQUIRED_ATTRS if a not in ds.attrs]
    if missing:
        raise CubeLayoutError(f"{where}: missing attribute(s) {missing}")
    return found


def write_cube(ds: xr.Dataset, path: str | Path) -> None:
    """Write a validated, NaN-free cube to a Zarr store at `path` atomically.

    Zarr format 3, one chunk per time step (all levels and the whole grid), shuffle + zstd
    compression (lossless), consolidated metadata. The store appears under `path` only once
    complete; an existing store there is replaced.
    """
    from zarr.codecs import BloscCodec

    path = Path(path)
    kind = validate_cube(ds, str(path))
    for name in VARIABLES[kind]:
        bad = int(np.count_nonzero(~np.isfinite(ds[name].values)))
        if bad:
            raise ValueError(f"{path}: refusing to write a {kind} cube with {bad} non-finite value(s) in {name!r}")
    out = ds.copy()
    encoding: dict[str, dict] = {}
    for name in out.variables:
        out[name].encoding = {}
    for name in VARIABLES[kind]:
        encoding[name] = {"chunks": (1, *out[name].shape[1:]), "compressors": [BloscCodec(**_COMPRESSOR)]}
    encoding["time"] = dict(_TIME_ENCODING)
    encoding["real_time"] = dict(_TIME_ENCODING)
    with atomic_path(path) as tmp, warnings.catch_warnings():
        # Zarr 3 stores consolidated metadata as an extension and says so; that is what we want.
        warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
        out.to_zarr(tmp, mode="w", consolidated=True, encoding=encoding, zarr_format=ZARR_FORMAT)


def missing_chunks(path: str | Path) -> dict[str, tuple[int, int, tuple[int, ...] | None]]:
    """Arrays of the Zarr store at `path` with chunks absent: name -> (missing, total, first missing chunk index).

    A missing chunk reads back as the fill value (NaN), so a damaged store would be used with
    holes; this lists the store once (no data is read).
    """
    import zarr

    group = zarr.open_group(str(path), mode="r")
    out: dict[str, tuple[int, int, tuple[int, ...] | None]] = {}
    for name, arr in group.arrays():
        total, have = int(arr.nchunks), int(arr.nchunks_initialized)
        if have < total:
            first = None
            encode = getattr(arr.metadata, "encode_chunk_key", None)
            if encode is not None:
                base = Path(path) / arr.path
                first = next((idx for idx in np.ndindex(*arr.cdata_shape) if not (base / encode(idx)).exists()), None)
            out[name] = (total - have, total, first)
    return out


BLOSC_HEADER = 16  # bytes: version, versionlz, flags, typesize, nbytes, blocksize, cbytes (uint32 LE)


def _ends_in_blosc(arr: object) -> bool:
    """Whether the chunk files of a zarr array are Blosc frames (Blosc its last codec, or its v2 compressor)."""
    meta = getattr(arr, "metadata", None)
    codecs = list(getattr(meta, "codecs", ()) or ())
    last = codecs[-1] if codecs else getattr(meta, "compressor", None)
    return last is not None and "blosc" in type(last).__name__.lower()


def cut_chunks(path: str | Path) -> dict[str, tuple[tuple[int, ...], int, int]]:
    """Arrays of the Zarr store at `path` with a Blosc chunk file cut short: name -> (first such chunk index,
    its size in bytes, the size its Blosc header declares, -1 when the header itself is cut).

    Blosc decodes a cut frame without an error, into wrong values (up to 1e38 in a wind cube), so
    each frame's own compressed size (`cbytes`) is compared with its file's size; only headers are
    read. Arrays in other codecs are left to their decoder, which refuses a cut frame.
    """
    import zarr

    group = zarr.open_group(str(path), mode="r")
    out: dict[str, tuple[tuple[int, ...], int, int]] = {}
    for name, arr in group.arrays():
        encode = getattr(arr.metadata, "encode_chunk_key", None)
        if encode is None or not _ends_in_blosc(arr):
            continue
        base = Path(path) / arr.path
        for idx in np.ndindex(*arr.cdata_shape):
            chunk = base / encode(idx)
            if not chunk.is_file():
                continue  # missing: `missing_chunks`
            size = chunk.stat().st_size
            with open(chunk, "rb") as f:
                head = f.read(BLOSC_HEADER)
            declared = int.from_bytes(head[12:16], "little") if len(head) == BLOSC_HEADER else -1
            if size != declared:
                out[name] = (idx, size, declared)
                break
    return out


def read_store(path: str | Path, load: bool = True) -> xr.Dataset:
    """Open the Zarr store at `path` as a Dataset after checking that every chunk of every array is present
    and that no Blosc chunk is cut short (`missing_chunks`, `cut_chunks`: zarr reads a missing chunk
    as the fill value and Blosc a cut one as garbage, both silently).

    FileNotFoundError if there is no store; CubeLayoutError naming the store, the array and the
    first missing or cut chunk otherwise. With `load` the arrays are read into memory and the store closed.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"wind cube {path} does not exist (build it with the winds stage)")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
        try:
            ds = xr.open_zarr(path, consolidated=None, chunks=None)
            holes = missing_chunks(path)
            cut = cut_chunks(path)
        except Exception as exc:  # zarr raises several types for a store that is not one
            raise CubeLayoutError(f"{path}: not a readable Zarr store ({exc})") from exc
    if cut:
        name, (idx, size, declared) = next(iter(sorted(cut.items())))
        ds.close()
        said = (f"its Blosc header declares {declared}" if declared >= 0
                else f"shorter than a Blosc header ({BLOSC_HEADER})")
        raise CubeLayoutError(f"{path}: variable {name!r} chunk {idx} (one chunk per time step: time index "
                              f"{idx[0]}) is {size} bytes, {said}: the store is incomplete (cut short by an interrupted copy?); "
                              "rebuild it with the winds stage")
    if holes:
        name, (n, total, first) = next(iter(sorted(holes.items())))
        at = "" if first is None else f", the first at chunk {first} (one chunk per time step: time index {first[0]})"
        others = f"; also {sorted(holes)[1:]}" if len(holes) > 1 else ""
        ds.close()
        raise CubeLayoutError(f"{path}: variable {name!r} lacks {n} of its {total} chunk(s){at}{others}: the store "
                              "is incomplete (copied or written only in part); rebuild it with the winds stage")
    if load:
        loaded = _load(ds, path)
        ds.close()
        return loaded
    return ds


def _load(ds: xr.Dataset, path: Path) -> xr.Dataset:
    """`ds` in memory; a chunk its codec cannot decode is a CubeLayoutError naming the store."""
    try:
        return ds.load()
    except (RuntimeError, ValueError, OSError) as exc:
        ds.close()
        raise CubeLayoutError(f"{path}: a chunk cannot be decoded ({exc}): the store is damaged or cut short; rebuild "
                              "it with the winds stage") from exc


def open_cube(path: str | Path, kind: CubeKind | None = None, load: bool = True) -> xr.Dataset:
    """Open a cube written by `write_cube`, validating its layout (and its kind, when given).

    Every chunk must be present (`read_store`). With `load` (default) the arrays are read into
    memory, checked to hold no NaN or infinite wind value, and the store is closed.
    """
    path = Path(path)
    ds = read_store(path, load=False)
    validate_cube(ds, str(path), kind)
    if load:
        loaded = _load(ds, path)
        ds.close()
        check_finite(loaded, str(path))
        return loaded
    return ds


def check_finite(ds: xr.Dataset, where: str = "cube") -> None:
    """CubeLayoutError naming `where`, the variable and the first time index if a wind variable holds NaN/inf."""
    for name in VARIABLES[cube_kind(ds, where)]:
        values = ds[name].values
        bad = ~np.isfinite(values)
        if bad.any():
            t = int(np.argwhere(bad)[0][0])
            raise CubeLayoutError(f"{where}: variable {name!r} has {int(bad.sum())} non-finite value(s), the first at "
                                  f"time index {t}; a cube must be complete (rebuild it with the winds stage)")
