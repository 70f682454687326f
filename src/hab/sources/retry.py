"""Retrying a network call with exponential backoff (shared by the ERA5 and UWyo downloads)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TypeVar

import requests

T = TypeVar("T")


class DownloadError(RuntimeError):
    """A download that failed for good (retries exhausted or a permanent error)."""


def is_transient(exc: BaseException) -> bool:
    """Whether `exc` is worth retrying: connection problems, timeouts, HTTP 408/429/5xx.

    HTTP 4xx (bad request, unauthorised, not found) and every other exception are permanent:
    retrying them would only repeat the same answer.
    """
    if isinstance(exc, requests.HTTPError):
        status = exc.response.status_code if exc.response is not None else None
        return status is None or status in (408, 429) or status >= 500
    return isinstance(
        exc,
        (requests.ConnectionError, requests.Timeout, requests.exceptions.ChunkedEncodingError,
         ConnectionError, TimeoutError),
    )


def with_retries(
    call: Callable[[], T],
    *,
    what: str,
    retries: int,
    backoff_s: float,
    transient: Callable[[BaseException], bool] = is_transient,
    sleep: Callable[[float], None] = time.sleep,
) -> T:
    """Run `call()`; on a transient error wait `backoff_s * 2**k` s and try again, `retries` times.

    A permanent error is raised at once; after the last retry a `DownloadError` naming `what`
    (e.g. the station and time) is raised from the last error. `sleep` is injectable for tests.
    """
    attempt = 0
    while True:
        try:
            return call()
        except Exception as exc:
            if not transient(exc):
                raise
            if attempt >= retries:
                raise DownloadError(
                    f"{what}: giving up after {attempt + 1} attempts; last error: {exc}"
                ) from exc
            wait = backoff_s * 2**attempt
            print(f"{what}: {type(exc).__name__}: {exc}; retrying in {wait:g} s "
                  f"({attempt + 1}/{retries})", file=sys.stderr)
            sleep(wait)
            attempt += 1
