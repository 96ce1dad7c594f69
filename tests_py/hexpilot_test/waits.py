"""Waiting without hanging: poll a condition until a deadline, or run a blocking call (MAVSDK's
synchronous API) in a worker thread with a backstop timeout."""

from __future__ import annotations

import threading
import time
from typing import Callable


def wait_until(pred: Callable[[], bool], timeout_s: float, what: str, poll_s: float = 0.1):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(poll_s)
    raise AssertionError(f"{what} not true within {timeout_s:.1f} s")


def bounded(fn: Callable, *args, timeout_s: float, what: str):
    """Run a blocking MAVSDK call in a worker thread; fail clearly if it does not return in
    `timeout_s` wall seconds (MAVSDK's own timeouts should fire first; this is the backstop)."""
    result: dict = {}

    def run():
        try:
            result["value"] = fn(*args)
        except BaseException as e:  # re-raised in the test thread
            result["error"] = e

    t = threading.Thread(target=run, name=f"mavsdk:{what}", daemon=True)
    t.start()
    t.join(timeout_s)
    if t.is_alive():
        raise AssertionError(f"MAVSDK {what} did not return within {timeout_s:.0f} s")
    if "error" in result:
        raise result["error"]
    return result.get("value")
