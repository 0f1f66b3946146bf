# Set-up from nothing: `make test` and `make demo` create .venv and install the
# project with its dev extras whenever pyproject.toml or setup.py change.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test demo bench asan clean

$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The whole suite, then the renderer's tests again on a build of the C module
# with AddressSanitizer and UBSan.
test: $(STAMP)
	$(PY) -m pytest -q
	$(MAKE) asan

demo: $(STAMP)
	mkdir -p out
	$(VENV)/bin/mopc run examples/flaps.motion --dump-state out/flaps.jsonl

bench: $(STAMP)
	$(PY) benchmarks/pose_bench.py
	$(PY) benchmarks/bytecode_bench.py
	$(PY) benchmarks/compile_bench.py
	$(PY) benchmarks/render_bench.py

# The renderer's tests against a build of the C module with AddressSanitizer
# and UBSan (MOP_ASAN=1, read by csrc/build_raster.py). It gets a venv of its
# own under build/, so .venv keeps its normal build; Python itself is not
# instrumented, hence the preloaded libasan.
ASAN_VENV := build/venv-asan

asan:
	$(PYTHON) -m venv $(ASAN_VENV)
	$(ASAN_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(ASAN_VENV)/bin/python -m pip install --quiet '.[dev]'
	MOP_ASAN=1 $(ASAN_VENV)/bin/python -m pip install --quiet --no-deps --force-reinstall .
	cd $(ASAN_VENV) && LD_PRELOAD="$$($${CC:-gcc} -print-file-name=libasan.so)" \
	  ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  bin/pytest -q -p no:cacheprovider --import-mode=importlib --rootdir=$(CURDIR) \
	  $(CURDIR)/tests/runtime/test_raster.py

clean:
	rm -rf $(VENV) build *.egg-info out
