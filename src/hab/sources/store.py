"""The download store: every response bought from a service, kept under a key of its request.

Snakemake deletes a rule's declared outputs before it reruns the rule -- for a changed
parameter, a touched script ("Code has changed"), a forced run. A download that is a declared
output is therefore lost on such a rerun and asked for again (an ERA5 month is hours in the CDS
queue). So downloads go to a store that is never a Snakemake output::

    data/raw/store/{kind}/{key}{suffix}      e.g. data/raw/store/era5/3f2a...c1.nc

`key` is a hash of the request itself (dataset and CDS request fields; an IGRA2 file name), so
the same request finds its file and a different one gets a new file. Entries are only ever
added, each written under a temporary name and renamed once complete (`hab.core.io.atomic_path`),
and nothing here deletes one (a ``.lock`` file beside an entry only serialises parallel jobs). The rule's declared output is *derived* from the entry -- a hard
link, or a copy across file systems -- so a rerun re-derives it at once without the service.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hab.core.io import atomic_path, write_text_atomic

STORE_DIR = Path("data/raw/store")  # relative to the working directory (Snakemake's --directory)


def request_key(request: Any) -> str:
    """A stable 24-hex-digit key of a JSON-able request (mapping order does not matter)."""
    blob = json.dumps(request, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:24]


def entry_path(kind: str, key: str, suffix: str, root: str | Path = STORE_DIR) -> Path:
    """Where the entry `key` of `kind` (era5, igra2, ...) lives: ``{root}/{kind}/{key}{suffix}``."""
    return Path(root) / kind / f"{key}{suffix}"


def fetch_once(path: str | Path, write: Callable[[Path], object], request: Any | None = None) -> tuple[Path, bool]:
    """The store entry `path`, made by ``write(tmp)`` only when it does not exist yet.

    `write` must write the complete file to the temporary path it is given (any exception
    leaves no entry behind; an existing entry is never touched). With `request`, a
    ``{path}.request.json`` beside the entry records what was asked for. Returns
    (path, whether it was fetched now). A ``{path}.lock`` beside the entry serialises
    processes asking for the same entry: the second finds the first one's file.
    """
    path = Path(path)
    if path.is_file():
        return path, False
    path.parent.mkdir(parents=True, exist_ok=True)
    # parallel jobs (Snakemake months sharing an IGRA2 station file) wait for the first one's download
    with open(path.with_name(path.name + ".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.is_file():
            return path, False
        if request is not None:
            write_text_atomic(path.with_name(path.name + ".request.json"),
                              json.dumps(request, indent=1, sort_keys=True, default=str) + "\n")
        with atomic_path(path) as tmp:
            write(tmp)
            if not tmp.is_file():
                raise FileNotFoundError(f"{path}: the download returned without writing its file")
    return path, True


def derive(entry: str | Path, out: str | Path) -> Path:
    """Make `out` the same file as the store entry: a hard link, else (another file system) a copy.

    `out` appears atomically (linked or copied under a temporary name, then renamed over any
    old `out`); deleting `out` later removes only the link, never the entry's data.
    """
    entry, out = Path(entry), Path(out)
    if not entry.is_file():
        raise FileNotFoundError(f"{entry}: no such store entry")
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists() and os.path.samefile(entry, out):
        return out
    with atomic_path(out) as tmp:
        tmp.unlink(missing_ok=True)
        try:
            os.link(entry, tmp)
        except OSError:  # another file system, or links not supported
            shutil.copyfile(entry, tmp)
    return out
