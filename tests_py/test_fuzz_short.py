"""The short soak of `make test` (the full one is `make fuzz`, tests_py/fuzz/soak.py): 20,000
fuzz datagrams to both links from four source ports, then the vehicle still heartbeats on both
links with gaps of at most 1.2 s, stays under 50 MB, keeps mission, fence and every parameter
exactly as they were, and exits cleanly within 3 s of SIGTERM while a peer floods 1 us message
intervals."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "fuzz"))

import soak  # noqa: E402


def test_short_fuzz_keeps_heartbeats_state_and_clean_exit():
    r = soak.soak(count=20_000, rate=10_000.0, sources=4, speedup=1.0, seed=7,
                  max_gap_s=1.2, max_rss_mb=50.0, max_exit_s=3.0, log=lambda _s: None)
    assert r.datagrams >= 19_000, r.line()
    assert r.state == "intact", r.line()
    assert not r.problems, r.line()
