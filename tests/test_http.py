"""Spaced, retried GETs of the Iowa State and IGRA2 downloads (the UWyo rules: spacing, backoff, 404 = no data)."""

from __future__ import annotations

import pandas as pd
import pytest
import requests
import yaml

from hab.core.config import Station
from hab.sources import iastate
from hab.sources.http import SpacedGetter
from hab.sources.retry import DownloadError

OUN = Station(id="OUN", wmo=72357, name="Norman, OK", lat=35.18, lon=-97.44, elevation_m=345)


@pytest.fixture
def fast(cfg):
    return cfg.soundings.with_("request_delay_s", 0.0, "retries", 2, "backoff_s", 0.5)


def _response(status: int, text: str = "") -> requests.Response:
    r = requests.Response()
    r.status_code, r._content, r.reason, r.url = status, text.encode(), "reason", "http://x"
    return r


class FakeSession:
    """Answers each GET with the next item (an exception is raised, a response returned); records params."""

    def __init__(self, answers):
        self.answers, self.calls = list(answers), []

    def get(self, url, params=None, timeout=None):
        assert timeout is not None
        self.calls.append((url, params))
        a = self.answers.pop(0)
        if isinstance(a, BaseException):
            raise a
        return a


def _iastate_body(fixtures_dir) -> str:
    data = yaml.safe_load((fixtures_dir / "iastate/iastate_sounding.yaml").read_text())
    return data["interactions"][0]["response"]["body"]["string"]


def test_transient_errors_are_retried_with_backoff(fixtures_dir, fast):
    session = FakeSession([requests.ConnectionError("reset"), _response(503, "busy"), _response(200, _iastate_body(fixtures_dir))])
    sleeps: list[float] = []
    getter = SpacedGetter(fast, session=session, sleep=sleeps.append)
    df = iastate.IastateFetcher(fast, getter=getter, bulk=False)(OUN, pd.Timestamp("1999-05-04 00:00"))
    assert sleeps == [0.5, 1.0] and len(df) == 59 and getter.requests_sent == 3
    assert session.calls[0] == ("http://mesonet.agron.iastate.edu/json/raob.py", {"ts": "199905040000", "station": "OUN"})


def test_after_the_last_retry_the_error_names_the_request(fast):
    getter = SpacedGetter(fast, session=FakeSession([requests.Timeout("slow")] * 3), sleep=lambda s: None)
    with pytest.raises(DownloadError, match=r"Iowa State RAOB archive 2023-07-01 00Z \(all stations\): giving up after 3"):
        iastate.IastateFetcher(fast, getter=getter)(OUN, pd.Timestamp("2023-07-01 00:00"))


def test_404_is_no_data_and_400_is_an_error(fast):
    getter = SpacedGetter(fast, session=FakeSession([_response(404, "nope"), _response(400, "bad")]), sleep=lambda s: None)
    assert getter.get("http://x/a") is None
    with pytest.raises(requests.HTTPError):
        getter.get("http://x/b")
    assert getter.requests_sent == 2  # a permanent error is not retried


def test_requests_are_spaced_by_the_configured_delay(fast):
    now = [100.0]
    sleeps: list[float] = []

    def sleep(s):
        sleeps.append(s)
        now[0] += s

    config = fast.with_("request_delay_s", 2.0)
    getter = SpacedGetter(config, session=FakeSession([_response(200)] * 3), sleep=sleep, clock=lambda: now[0])
    getter.get("http://x")
    now[0] += 0.5
    getter.get("http://x")
    now[0] += 5.0
    getter.get("http://x")
    assert sleeps == [1.5]
