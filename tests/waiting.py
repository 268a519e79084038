"""Waits on a condition, never on time alone: every wait that can time out fails, naming what it
waited for and what it saw last, instead of letting the test go on to fail for another reason."""
from __future__ import annotations

import time
from typing import Callable, TypeVar

T = TypeVar("T")
POLL_S = 0.05


class WaitTimeout(AssertionError):
    """A condition a test or harness waited for did not come in time (an AssertionError, so pytest
    reports it as the test's failure)."""


def wait_until(condition: Callable[[], T], timeout_s: float, what: str, seen: Callable[[], object] | None = None) -> T:
    """Poll `condition()` until it is truthy and return its value; raise WaitTimeout naming `what`
    (and `seen()`, the state last seen) after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while not (value := condition()):
        if time.monotonic() > deadline:
            raise WaitTimeout(f"waited {timeout_s:g} s for {what}" + (f"; last seen: {seen()}" if seen else ""))
        time.sleep(POLL_S)
    return value
