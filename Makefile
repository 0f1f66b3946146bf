# Set-up from nothing: `make test` and `make demo` create .venv and install the
# project with its dev extras whenever pyproject.toml or setup.py change.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BUILT  := $(VENV)/.built-c
CSRC   := $(wildcard csrc/*)

.PHONY: test lint demo images bench fuzz asan scalar othercpu vscode browser clean

$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP) $(BUILT)

# The editable install compiles the C modules; an edit under csrc/ rebuilds
# them (through pip, as the install does, never by running the build script).
$(BUILT): $(STAMP) $(CSRC)
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(BUILT)

# The lint (ruff) of every Python file and the type check (mypy) of the
# package, both configured in pyproject.toml; they take a minute at most, so
# make test runs them first. mypy reads the package as it is installed
# (runtime/ as mop/runtime and so on, as setup.py maps it), laid out in links.
TYPECHECK := build/typecheck

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	rm -rf $(TYPECHECK) && mkdir -p $(TYPECHECK)/mop
	for f in mop/*; do ln -s "$(CURDIR)/$$f" $(TYPECHECK)/mop/; done
	ln -s $(CURDIR)/runtime $(TYPECHECK)/mop/runtime
	ln -s $(CURDIR)/grammar $(TYPECHECK)/mop/grammar
	ln -s $(CURDIR)/examples $(TYPECHECK)/mop/examples
	$(VENV)/bin/mypy

# The lint, the whole suite, then the tests of the C modules (renderer and pose) again on
# a build with AddressSanitizer and UBSan, the renderer's and the picture tests
# on its scalar build, then the VS Code extension: its npm dependencies, its
# grammar tests and its .vsix.
test: $(BUILT) browser
	$(MAKE) lint
	$(PY) -m pytest -q
	$(MAKE) othercpu
	$(MAKE) asan
	$(MAKE) scalar
	$(MAKE) vscode

# The studio's tests (tests/studio/) drive Debian's Chromium through
# Playwright; Playwright's own browser download is never used. A machine
# without it gets it from apt (as root, or through sudo).
CHROMIUM := /usr/bin/chromium
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

browser:
	@test -x $(CHROMIUM) || { $(SUDO) apt-get update -q && \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium; }

# The numeric tests again as another CPU computes them (docs/testing.md):
# OpenBLAS's kernels for an older x86-64, and numpy's transcendental functions
# and linear algebra moved by up to one ulp, as another vector unit may give.
othercpu: $(BUILT)
	OPENBLAS_CORETYPE=Prescott $(PY) -m pytest -q -p tests.ulp_noise tests/test_golden.py tests/test_compile.py \
	  tests/runtime/test_raster.py tests/runtime/test_pose.py tests/runtime/test_camera.py \
	  tests/runtime/test_solids.py tests/runtime/test_vm.py tests/test_tutorial.py

# The sample movies: the paper's one-minute film of the hand, its Figure 2 and
# the film's action map (its Figure 6); and CHARLIE walking to the table. The
# hand is drawn as a smooth skin (subdivided twice) with anti-aliased edges.
demo: $(BUILT)
	mkdir -p out
	$(VENV)/bin/mopc run examples/hand-minute.mop --size 640x480 --subdivide 2 --aa -o out/hand-minute.mp4 --timings
	$(VENV)/bin/mopc contact examples/figure2.mop --frames 11 --subdivide 2 --aa -o out/figure2.png
	$(VENV)/bin/mopc timeline examples/hand-minute.mop -o out/hand-minute-map.svg
	$(VENV)/bin/mopc run examples/charlie.mop -o out/charlie.mp4
	@echo
	@echo "the movie:         out/hand-minute.mp4  (1,440 frames, 640x480, 24 frames a second)"
	@echo "Figure 2:          out/figure2.png"
	@echo "the action map:    out/hand-minute-map.svg"
	@echo "the walk:          out/charlie.mp4  (IN FRAMES T TO T+400 WALK CHARLIE TO TABLE)"

# The pictures of the hand in README.md and docs/, drawn again from the films
# (after a change to examples/make_hand.py).
images: $(BUILT)
	$(PY) docs/images/make_images.py

bench: $(BUILT)
	$(PY) benchmarks/pose_bench.py
	$(PY) benchmarks/bytecode_bench.py
	$(PY) benchmarks/compile_bench.py
	$(PY) benchmarks/render_bench.py
	$(PY) benchmarks/hostile_bench.py

# The fuzz targets (tests/fuzz/) for FUZZ_MINUTES each, one after another at
# low priority, from random seeds; what breaks the promise is shrunk and saved
# under tests/fuzz/found/ (docs/testing.md). `make test` runs a few seconds of
# each from a fixed seed.
FUZZ_MINUTES ?= 10
FUZZ_TARGETS ?= body motion mop mob lsp raster

fuzz: $(BUILT)
	@failed=; for t in $(FUZZ_TARGETS); do \
	  echo "fuzz: $$t for $(FUZZ_MINUTES) min"; \
	  MOP_FUZZ_MINUTES=$(FUZZ_MINUTES) nice $(PY) -m pytest -q -s -p no:cacheprovider \
	    "tests/fuzz/test_targets.py::test_fuzz_target[$$t]" || failed="$$failed $$t"; \
	done; \
	if [ -n "$$failed" ]; then echo "fuzz: findings in$$failed, saved under tests/fuzz/found/"; exit 1; fi

# The tests of the C modules, the renderer's and the pose's, against a build
# with AddressSanitizer and UBSan (MOP_ASAN=1, read by csrc/build_c.py). It gets a venv of its own under build/, so .venv keeps
# its normal build; Python itself is not instrumented, hence the preloaded
# libasan.
ASAN_VENV := build/venv-asan

asan:
	$(PYTHON) -m venv $(ASAN_VENV)
	$(ASAN_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(ASAN_VENV)/bin/python -m pip install --quiet '.[dev]'
	MOP_ASAN=1 $(ASAN_VENV)/bin/python -m pip install --quiet --no-deps --force-reinstall .
	cd $(ASAN_VENV) && LD_PRELOAD="$$($${CC:-gcc} -print-file-name=libasan.so)" \
	  ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  bin/pytest -q -p no:cacheprovider --import-mode=importlib --rootdir=$(CURDIR) \
	  $(CURDIR)/tests/runtime/test_raster.py $(CURDIR)/tests/runtime/test_solids.py $(CURDIR)/tests/runtime/test_pose.py \
	  $(CURDIR)/tests/runtime/test_subdivide.py $(CURDIR)/tests/runtime/test_aa.py $(CURDIR)/tests/runtime/test_yuv.py

# The renderer's tests and the picture tests against its scalar build, the C
# that CPUs without SSE2 get (MOP_NO_SIMD=1, read by csrc/build_c.py), in a venv
# of its own under build/ as for asan. test_raster_builds.py renders a set of
# frames with this build and with .venv's (SSE2 on x86-64) and holds them to
# the same bytes.
SCALAR_VENV := build/venv-scalar
SCALAR_TESTS := runtime/test_raster.py runtime/test_solids.py runtime/test_raster_builds.py \
  runtime/test_aa.py runtime/test_yuv.py test_pictures.py test_hand.py

scalar: $(BUILT)
	$(PYTHON) -m venv $(SCALAR_VENV)
	$(SCALAR_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(SCALAR_VENV)/bin/python -m pip install --quiet '.[dev]'
	MOP_NO_SIMD=1 $(SCALAR_VENV)/bin/python -m pip install --quiet --no-deps --force-reinstall .
	cd $(SCALAR_VENV) && MOP_REFERENCE_PYTHON=$(abspath $(PY)) \
	  bin/pytest -q -p no:cacheprovider --import-mode=importlib --rootdir=$(CURDIR) \
	  $(addprefix $(CURDIR)/tests/,$(SCALAR_TESTS))

# The VS Code extension: its grammar tests, its tests of the built extension
# (the one end to end starts the server from .venv, hence $(BUILT)), then
# mop.vsix (Node 20 and npm).
vscode: $(BUILT)
	cd editors/vscode && npm install --no-audit --no-fund && npm test && npm run package

clean:
	rm -rf $(VENV) build *.egg-info out
