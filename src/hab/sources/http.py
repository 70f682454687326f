"""Polite GET requests to the upper-air services (Iowa State, IGRA2): spaced, retried, with a timeout.

The same rules as the UWyo download (`hab.sources.uwyo.UwyoFetcher`): at least
`SoundingsConfig.request_delay_s` between two requests, connection errors, timeouts and HTTP
408/429/5xx retried `retries` times with exponential backoff (`hab.sources.retry`), HTTP 404
reported as "no data" (None) rather than an error. Requests go through siphon's HTTP session
(its User-Agent and options) so they are what siphon itself would send.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import requests

from hab.core.config import SoundingsConfig
from hab.sources.retry import with_retries


def siphon_session() -> requests.Session:
    """A new session as siphon's `HTTPEndPoint` makes it."""
    from siphon.http_util import session_manager

    return session_manager.create_session()


@dataclass
class SpacedGetter:
    """``get(url, params, what)`` -> response, or None on HTTP 404; `sleep`/`clock` injectable for tests."""

    config: SoundingsConfig
    session: requests.Session = field(default_factory=siphon_session)
    timeout_s: float = 120.0
    sleep: Callable[[float], None] = _time.sleep
    clock: Callable[[], float] = _time.monotonic
    requests_sent: int = field(default=0, init=False)
    _last: float | None = field(default=None, init=False, repr=False)

    def _once(self, url: str, params: Mapping[str, str] | None) -> requests.Response:
        if self._last is not None:
            wait = self.config.request_delay_s - (self.clock() - self._last)
            if wait > 0:
                self.sleep(wait)
        self._last = self.clock()
        self.requests_sent += 1
        resp = self.session.get(url, params=params, timeout=self.timeout_s)
        if resp.status_code != 404:
            resp.raise_for_status()
        return resp

    def get(self, url: str, params: Mapping[str, str] | None = None, what: str = "") -> requests.Response | None:
        """The response to GET `url` with `params`; None when the server answers 404 (no such data)."""
        resp = with_retries(lambda: self._once(url, params), what=what or url, retries=self.config.retries,
                            backoff_s=self.config.backoff_s, sleep=self.sleep)
        return None if resp.status_code == 404 else resp
