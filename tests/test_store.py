"""The download store: request keys, entries written once and atomically, outputs derived by hard link."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from hab.sources import store


def test_the_key_is_the_request_whatever_the_order_of_its_fields():
    a = {"dataset": "reanalysis-era5-pressure-levels", "request": {"day": ["01", "02"], "time": ["00:00"]}}
    b = {"request": {"time": ["00:00"], "day": ["01", "02"]}, "dataset": "reanalysis-era5-pressure-levels"}
    assert store.request_key(a) == store.request_key(b) and len(store.request_key(a)) == 24
    c = {"dataset": "reanalysis-era5-pressure-levels", "request": {"day": ["01", "03"], "time": ["00:00"]}}
    assert store.request_key(c) != store.request_key(a)
    assert store.entry_path("era5", "k", ".nc", "root") == Path("root/era5/k.nc")
    assert store.entry_path("igra2", "k", ".zip") == Path("data/raw/store/igra2/k.zip")


def test_an_entry_is_written_once_and_a_failed_write_leaves_nothing(tmp_path):
    path = tmp_path / "era5/abc.nc"
    calls = []

    def write(tmp):
        calls.append(tmp)
        tmp.write_bytes(b"data")

    got, fetched = store.fetch_once(path, write, request={"a": 1})
    assert (got, fetched) == (path, True) and path.read_bytes() == b"data"
    assert calls[0] != path and calls[0].parent == path.parent  # written under a temporary name
    assert (tmp_path / "era5/abc.nc.request.json").read_text() == '{\n "a": 1\n}\n'
    got, fetched = store.fetch_once(path, write)
    assert fetched is False and len(calls) == 1

    def broken(tmp):
        tmp.write_bytes(b"half")
        raise ConnectionError("lost")

    with pytest.raises(ConnectionError):
        store.fetch_once(tmp_path / "era5/def.nc", broken)
    assert sorted(p.name for p in (tmp_path / "era5").iterdir() if p.suffix != ".lock") == ["abc.nc", "abc.nc.request.json"]
    with pytest.raises(FileNotFoundError, match="ghi.nc: the download returned without writing"):
        store.fetch_once(tmp_path / "era5/ghi.nc", lambda tmp: None)


def test_a_derived_output_is_a_link_whose_deletion_keeps_the_entry(tmp_path):
    entry = tmp_path / "store/era5/abc.nc"
    entry.parent.mkdir(parents=True)
    entry.write_bytes(b"bought once")
    out = tmp_path / "data/raw/era5/2023-07.nc"
    store.derive(entry, out)
    assert os.path.samefile(entry, out)
    out.unlink()  # what Snakemake does before it reruns the rule
    assert entry.read_bytes() == b"bought once"
    out.write_bytes(b"stale")
    store.derive(entry, out)
    assert os.path.samefile(entry, out) and out.read_bytes() == b"bought once"
    store.derive(entry, out)  # already the entry: nothing to do
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]
    with pytest.raises(FileNotFoundError, match="no such store entry"):
        store.derive(tmp_path / "store/era5/none.nc", out)


def test_a_second_asker_waits_for_the_first_download_instead_of_repeating_it(tmp_path):
    path = tmp_path / "igra2/USM00072274-data.txt.zip"
    started, release = threading.Event(), threading.Event()
    writes = []

    def slow(tmp):
        writes.append("first")
        started.set()
        assert release.wait(10)
        tmp.write_bytes(b"zip")

    first = threading.Thread(target=store.fetch_once, args=(path, slow))
    first.start()
    assert started.wait(10)
    results = []
    second = threading.Thread(target=lambda: results.append(store.fetch_once(path, lambda tmp: writes.append("second"))))
    second.start()
    second.join(0.3)
    assert second.is_alive()  # waiting on the lock, not downloading
    release.set()
    first.join(10)
    second.join(10)
    assert writes == ["first"] and results == [(path, False)] and path.read_bytes() == b"zip"
