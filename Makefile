# Set-up from nothing: `make test` and `make demo` create .venv and install the
# project with its dev extras whenever pyproject.toml or setup.py change.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test demo bench clean

$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

demo: $(STAMP)
	mkdir -p out
	$(VENV)/bin/mopc run examples/flaps.motion --dump-state out/flaps.jsonl

bench: $(STAMP)
	$(PY) benchmarks/pose_bench.py
	$(PY) benchmarks/bytecode_bench.py
	$(PY) benchmarks/compile_bench.py

clean:
	rm -rf $(VENV) build *.egg-info out
