# hsv_env: the two commands of the README.
#   make test   sets everything up from nothing and runs every test (Rust and Python), lint, the type
#               checks, the stub check and the strict docs build.
#   make bench  sets everything up and runs the main job (controllers on the public suite, realistic, then the ideal and the faults suites).
SHELL := /bin/bash
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
PIP := $(VPY) -m pip
STAMP := $(VENV)/.installed

.PHONY: test bench venv install lint doc docs stubtest wheel wheel-test rust-test py-test perf zero-input clean

$(VPY):
	$(PY) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

$(STAMP): $(VPY) pyproject.toml Cargo.toml
	$(PIP) install -q "maturin>=1.9.4,<2" "ziglang>=0.13"
	$(PIP) install -q -e ".[test,ray,docs]"
	touch $(STAMP)

venv: $(STAMP)

# What the benchmark needs and nothing more: the build tools, the package with its bench extra
# (torch from the Python package index: its only source on a machine that reaches no other).
# Says what it does meanwhile.
BENCH_STAMP := $(VENV)/.bench-installed
$(BENCH_STAMP): $(VPY) pyproject.toml Cargo.toml
	@echo "make bench: installing the build tools (maturin, zig) into $(VENV)"
	$(PIP) install -q "maturin>=1.9.4,<2" "ziglang>=0.13"
	@echo "make bench: installing torch (about 2 minutes)"
	$(PIP) install -q "torch>=2.2"
	@echo "make bench: compiling the Rust core (release, a few minutes on 2 cores) and installing hsv_env[bench]"
	set -o pipefail; $(PIP) install -v -e ".[bench]" 2>&1 | awk '/^ *(Compiling|Finished|Successfully installed)/ {sub(/^ */, "  "); print; fflush()}'
	touch $@

# Rebuild the extension in place (after Rust changes).
install: $(STAMP)
	$(PIP) install -q --no-deps --no-build-isolation -e .

lint: $(STAMP)
	cargo fmt --all -- --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --lib --features python -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --features python
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

# _core.pyi against the built extension (justified exceptions only: stubtest-allowlist.txt).
stubtest: install
	$(VPY) -m mypy.stubtest hsv_env._core --allowlist stubtest-allowlist.txt

# The documentation site (mkdocs.yml, docs/) into site/; strict: a broken link fails.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# The API docs must build without a warning (units are written (rad), never [rad]).
doc:
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --features python

rust-test:
	cargo test --release

py-test: install
	$(VENV)/bin/pytest -q

test: lint
	cargo test --release
	$(MAKE) install
	$(MAKE) stubtest
	$(MAKE) docs
	$(VENV)/bin/pytest -q
	$(MAKE) wheel-test

# A portable wheel (manylinux2014 = glibc >= 2.17, abi3 = CPython >= 3.10), linked with zig from PyPI.
WHEEL_DIR ?= dist
wheel: $(STAMP)
	rm -f $(WHEEL_DIR)/hsv_env-*.whl
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/maturin build --release --zig --compatibility manylinux2014 --out $(WHEEL_DIR)

# Install that wheel into a fresh venv without torch and fly one episode.
wheel-test: wheel
	HSV_WHEEL_DIR=$(WHEEL_DIR) $(VENV)/bin/pytest -q tests/wheel

bench: $(BENCH_STAMP)
	@echo "make bench: rebuilding the extension if the Rust sources changed"
	$(PIP) install -q --no-deps --no-build-isolation -e .
	@echo "make bench: the public suite (1000 episodes per entry), then ideal, faults, attitude and attitude_faults"
	$(VPY) -m hsv_env.bench --out bench_out
	$(VPY) -m hsv_env.bench --suite ideal --out bench_out/ideal
	$(VPY) -m hsv_env.bench --suite faults --out bench_out/faults
	$(VPY) -m hsv_env.bench --suite attitude --out bench_out/attitude --update-readme docs/attitude.md
	$(VPY) -m hsv_env.bench --suite attitude_faults --out bench_out/attitude_faults --update-readme docs/attitude.md

zero-input: install
	$(VPY) -m hsv_env.zero_input --paper --plot docs/zero_input.png --csv bench_out/zero_input.csv

perf: install
	$(VPY) -m hsv_env.perf

clean:
	rm -rf target $(VENV) python/hsv_env/_core*.so dist site
