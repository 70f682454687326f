"""Whether a netCDF file is whole: the size its own header implies against the size on disk.

A netCDF file cut short (an interrupted download or copy) is not always refused by the netCDF
library: a classic (netCDF3) file's header, at its start, declares every variable and the number
of records, and the library reads the bytes past the end of the file as zeros (or fill values),
so the later records' values come back wrong without an error. Both CDS layouts exist in both
formats, so both are checked before any value is used:

- classic netCDF (``CDF\\x01`` 32-bit offsets, ``CDF\\x02`` 64-bit offsets, ``CDF\\x05`` 64-bit
  data): the header is parsed (dimensions, attributes, variables with their type, shape and
  offset) and the end of the last variable's data, fixed-size and record variables alike (every
  record the header counts), must lie inside the file;
- netCDF4 (HDF5): the superblock at the start records the file's end-of-file address, which the
  file must reach.

The layout is that of the netCDF classic format specification (NetCDF User's Guide, "File
Format Specifications") and of the HDF5 superblock (HDF5 File Format Specification, versions
0-3).
"""

from __future__ import annotations

import struct
from pathlib import Path

# classic netCDF: nc_type -> bytes per value
_TYPE_SIZE = {1: 1, 2: 1, 3: 2, 4: 4, 5: 4, 6: 8, 7: 1, 8: 2, 9: 4, 10: 8, 11: 8}
_DIMENSION, _VARIABLE, _ATTRIBUTE = 0x0A, 0x0B, 0x0C
_STREAMING = 0xFFFFFFFF  # numrecs of a file still being written: the record count is not known
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


class _Cut(Exception):
    """The header itself ends early."""


class _Reader:
    """Big-endian reads from the header bytes of a classic netCDF file."""

    def __init__(self, data: bytes, version: int) -> None:
        self.data, self.pos, self.version = data, 4, version

    def take(self, n: int) -> bytes:
        if self.pos + n > len(self.data):
            raise _Cut
        out = self.data[self.pos:self.pos + n]
        self.pos += n
        return out

    def int32(self) -> int:
        return int(struct.unpack(">I", self.take(4))[0])

    def length(self) -> int:
        """A count or dimension length: 4 bytes, 8 in the 64-bit data format (CDF5)."""
        return int(struct.unpack(">Q", self.take(8))[0]) if self.version == 5 else self.int32()

    def offset(self) -> int:
        """A variable's begin: 4 bytes in CDF1, 8 in CDF2 and CDF5."""
        return int(struct.unpack(">Q", self.take(8))[0]) if self.version in (2, 5) else self.int32()

    def name(self) -> str:
        n = self.length()
        text = self.take(n)
        self.take(-n % 4)
        return text.decode("utf-8", errors="replace")

    def attributes(self) -> None:
        tag, n = self.int32(), self.length()
        if tag not in (0, _ATTRIBUTE):
            raise ValueError(f"bad attribute list tag {tag:#x}")
        for _ in range(n):
            self.name()
            kind, count = self.int32(), self.length()
            size = _TYPE_SIZE.get(kind)
            if size is None:
                raise ValueError(f"unknown attribute type {kind}")
            self.take(count * size + (-count * size % 4))


def classic_problem(path: Path) -> str:
    """Why the classic netCDF file `path` is not whole ("" when it is): its size against the end of
    the data its header declares (every fixed-size variable, and every record it counts)."""
    size = path.stat().st_size
    chunk = 1 << 16
    while True:  # the header is read in growing pieces until it parses (ERA5's are a few kB)
        with open(path, "rb") as f:
            head = f.read(min(size, chunk))
        try:
            return _classic_problem(head, size)
        except _Cut:
            if len(head) >= size:
                return (f"the file is {size} bytes and its header is cut short (it declares more than that): cut "
                        "short by an interrupted download or copy?")
            chunk *= 8


def _classic_problem(head: bytes, size: int) -> str:
    version = head[3] if len(head) > 3 else 0
    if version not in (1, 2, 5):
        return f"unknown classic netCDF version byte {version}"
    r = _Reader(head, version)
    try:
        numrecs = r.length()
        tag, ndims = r.int32(), r.length()
        dims = []
        for _ in range(ndims if tag == _DIMENSION else 0):
            r.name()
            dims.append(r.length())
        r.attributes()
        tag, nvars = r.int32(), r.length()
        variables = []
        for _ in range(nvars if tag == _VARIABLE else 0):
            name = r.name()
            ids = [r.length() for _ in range(r.length())]
            r.attributes()
            kind, _vsize, begin = r.int32(), r.length(), r.offset()
            variables.append((name, [dims[i] for i in ids], _TYPE_SIZE.get(kind, 1), begin))
    except (ValueError, IndexError) as exc:
        return f"its classic netCDF header cannot be read ({exc})"
    record = [v for v in variables if v[1] and v[1][0] == 0]
    slab = {name: type_size * _product(shape[1:]) for name, shape, type_size, _ in record}
    recsize = sum(s + (-s % 4) for s in slab.values()) if len(record) > 1 else sum(slab.values())
    need, last = 0, ""
    for name, shape, type_size, begin in variables:
        if shape and shape[0] == 0:
            if numrecs == _STREAMING or numrecs == 0:
                continue
            end = begin + (numrecs - 1) * recsize + slab[name]
        else:
            end = begin + type_size * _product(shape)
        if end > need:
            need, last = end, name
    if size < need:
        recs = f", {numrecs} record(s)" if record and numrecs != _STREAMING else ""
        return (f"the file is {size} bytes but its header declares {len(variables)} variable(s){recs} that end at "
                f"byte {need} (variable {last}): cut short by an interrupted download or copy?")
    return ""


def hdf5_problem(path: Path) -> str:
    """Why the netCDF4 (HDF5) file `path` is not whole ("" when it is, or when its superblock has
    no end-of-file address to check): its size against the superblock's end-of-file address."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(96)
    if not head.startswith(HDF5_SIGNATURE) or len(head) < 12:
        return f"the file is {size} bytes and its HDF5 superblock is cut short"
    version = head[8]
    if version in (0, 1):
        offsets = head[13]
        start = 24 + (4 if version == 1 else 0)  # base address, free space, EOF, driver, each `offsets` bytes
        fields = (start, start + 2 * offsets)
    elif version in (2, 3):
        offsets = head[9]
        fields = (12, 12 + 2 * offsets)  # base address, extension, EOF
    else:
        return ""
    if offsets not in (2, 4, 8) or fields[1] + offsets > len(head):
        return f"the file is {size} bytes and its HDF5 superblock is cut short"
    fmt = {2: "<H", 4: "<I", 8: "<Q"}[offsets]
    base = struct.unpack(fmt, head[fields[0]:fields[0] + offsets])[0]
    eof = struct.unpack(fmt, head[fields[1]:fields[1] + offsets])[0]
    undefined = (1 << (8 * offsets)) - 1
    if base == undefined or eof == undefined:
        return ""
    if size < base + eof:
        return (f"the file is {size} bytes but its HDF5 superblock says it ends at byte {base + eof}: cut short by "
                "an interrupted download or copy?")
    return ""


def problem(path: str | Path) -> str:
    """Why the netCDF file `path` (classic or netCDF4) is not whole, or "" (also for other files)."""
    path = Path(path)
    with open(path, "rb") as f:
        magic = f.read(8)
    if magic and len(magic) < 8 and (HDF5_SIGNATURE.startswith(magic) or b"CDF".startswith(magic[:3])):
        return f"the file is {len(magic)} byte(s), cut short inside its netCDF signature"
    if magic.startswith(b"CDF"):
        return classic_problem(path)
    if magic.startswith(HDF5_SIGNATURE):
        return hdf5_problem(path)
    return ""


def _product(shape: list[int]) -> int:
    out = 1
    for n in shape:
        out *= n
    return out
