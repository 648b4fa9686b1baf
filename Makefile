# quadsmc: `make demo` and `make test` set everything up from nothing (Rust toolchain, Python 3, pip).
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
# Two stamps: the demo's light set (python/requirements-demo.txt: no torch) and the full
# development set on top of it (python/requirements-dev.txt: RL stack, pytest, linters).
DEMO_STAMP := $(VENV)/.demo-stamp
STAMP := $(VENV)/.deps-stamp
CARGO ?= cargo
MATURIN = VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release -m python/Cargo.toml

.PHONY: demo test test-rust test-python lint develop develop-demo venv bench clean

$(DEMO_STAMP): python/requirements-demo.txt
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip >/dev/null
	$(VPY) -m pip install -r python/requirements-demo.txt
	touch $(DEMO_STAMP)

$(STAMP): $(DEMO_STAMP) python/requirements-dev.txt
	$(VPY) -m pip install -r python/requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP)

## Build the Rust extension into the venv (release: the env is benchmarked through it).
develop: $(STAMP)
	$(MATURIN)

## The extension in the demo's light venv only.
develop-demo: $(DEMO_STAMP)
	$(MATURIN)

## The main job: the paper's comparison (4 SMCs + PID + SE(3), 8 scenarios, the rigid body and
## the simplified model) as out/results.json, out/report.md and out/fig/*.png (docs/PAPER.md).
demo: develop-demo
	$(VPY) -m quadsmc reproduce --out out

test: test-rust test-python

test-rust:
	$(CARGO) test --workspace --exclude quadsmc-python

test-python: develop
	$(VPY) -m pytest python/tests -q

lint: $(STAMP)
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python
	$(VPY) -m mypy python/quadsmc --ignore-missing-imports

bench:
	$(CARGO) run --release --example bench


clean:
	rm -rf $(VENV) target
