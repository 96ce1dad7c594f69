# hexpilot — the two commands a user needs: `make run` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo
PYTHON ?= python3
VENV := tests_py/.venv
BIN := target/release/hexpilot

.PHONY: run build build-tests test test-rust test-py venv bench fmt lint ci clean

## Start the vehicle with the default parameters at the default home (Ctrl-C to stop).
run: build
	$(BIN) run

build:
	$(CARGO) build --release

## Build, run the Rust tests, create the Python venv from pinned requirements, run pytest.
## The one cargo build (binary, unit and integration tests) and the venv install run side by
## side: pip waits on the network and the disk, cargo on the CPU.
test:
	$(MAKE) -j2 build-tests venv
	$(MAKE) test-rust test-py

## The release binary and every test binary, in one cargo invocation.
build-tests:
	$(CARGO) test --release --no-run

## Every test binary runs even when one fails (a red architecture test hides nothing).
test-rust:
	$(CARGO) test --release --no-fail-fast

$(VENV)/.installed: tests_py/requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r tests_py/requirements.txt
	touch $@

venv: $(VENV)/.installed

test-py: build venv
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python -m pytest -q -n 3 --dist load tests_py

## Benchmarks (results go to docs/benchmarks.md by hand, with machine and date).
bench: build venv
	$(CARGO) bench
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/bench/boot_time.py
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/bench/flight_bench.py
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/bench/offboard_cpu.py

## Soak/fuzz a real vehicle with 10^6 datagrams: heartbeat gaps, RSS, state, SIGTERM (one line).
fuzz: build venv
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/fuzz/soak.py --count 1000000

fmt:
	$(CARGO) fmt --all

## Every check besides the tests; the one list (`.ci/run` runs `make -k lint`, then `make test`).
LINTS := lint-fmt lint-clippy lint-core lint-doc lint-architecture
.PHONY: $(LINTS)
lint: $(LINTS)

lint-fmt:
	$(CARGO) fmt --all -- --check

lint-clippy:
	$(CARGO) clippy --all-targets -- -D warnings

## The pure core builds without the runtime (tokio, sockets, command line).
lint-core:
	$(CARGO) check --lib --no-default-features

lint-doc:
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps

## No cycle between top-level modules, no clock/tokio/socket/HashMap in the core, and the
## module graph in ARCHITECTURE.md up to date (also part of `cargo test`).
lint-architecture:
	$(CARGO) test --release --test it architecture::

## Exactly what CI runs.
ci:
	bash .ci/run

clean:
	$(CARGO) clean
	rm -rf $(VENV)
