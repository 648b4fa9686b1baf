# quadsmc: `make demo` and `make test` set everything up from nothing (Rust toolchain, Python 3, pip).
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.deps-stamp
CARGO ?= cargo

.PHONY: demo test test-rust test-python lint develop venv bench reproduce clean

$(STAMP): python/requirements-dev.txt
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip >/dev/null
	$(VPY) -m pip install -r python/requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP)

## Build the Rust extension into the venv (release: the env is benchmarked through it).
develop: $(STAMP)
	$(VENV)/bin/maturin develop --release -m python/Cargo.toml

demo:
	$(CARGO) run --release --example demo

test: test-rust test-python

test-rust:
	$(CARGO) test --workspace --exclude quadsmc-python

test-python: develop
	$(VPY) -m pytest python/tests -q

lint: $(STAMP)
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python

bench:
	$(CARGO) run --release --example bench

reproduce:
	$(CARGO) run --release --example reproduce

clean:
	rm -rf $(VENV) target
