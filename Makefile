# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SUDO   := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: demo test bench chart stability figures extension assets osmesa tracing bytecode clean

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "error: PYTHON=$(PYTHON) is older than 3.11; run e.g. make PYTHON=python3.13"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,chart,blender,dask]'
	touch $@

# Debian's libosmesa6: Mesa's real fixed-function pipeline, for the conformance tests;
# Mesa's EGL (llvmpipe), on which Blender's EEVEE runs without a GPU
osmesa:
	@{ /sbin/ldconfig -p | grep -q 'libOSMesa\.so' && /sbin/ldconfig -p | grep -q 'libEGL_mesa\.so'; } || \
	  { $(SUDO) apt-get update -qq && $(SUDO) DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri; }

# apitrace (capture and dump GL calls), Xvfb (an X server without a screen) and freeglut:
# the legacy-program tests build C programs, run them on Mesa under Xvfb and capture them
tracing:
	@{ command -v apitrace >/dev/null && command -v glretrace >/dev/null && command -v xvfb-run >/dev/null && \
	   [ -e /usr/include/GL/freeglut.h ] && [ -e /usr/include/GL/glu.h ] && command -v gcc >/dev/null; } || \
	  { $(SUDO) apt-get update -qq && $(SUDO) DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq apitrace xvfb xauth freeglut3-dev libglu1-mesa-dev gcc libgl1-mesa-dri; }

# the package's bytecode, as an installed copy has it: where Python writes none itself
# (PYTHONDONTWRITEBYTECODE) every process would compile its ~60 modules again
bytecode: $(STAMP)
	@$(PY) -m compileall -q -j 0 addon >/dev/null

demo: $(STAMP) bytecode
	$(PY) -m gl_lighting demo

test: $(STAMP) bytecode osmesa tracing
	GL_LIGHTING_REQUIRE_MESA=1 GL_LIGHTING_REQUIRE_EEVEE=1 $(PY) -m pytest -q

# the reference against llvmpipe, trace import, batch checks, and the checker's scaling
# (docs/chart-scaling.{csv,png}, rewritten by this full run only); best run on a quiet machine
bench: $(STAMP) bytecode osmesa tracing
	$(PY) tests/bench/bench_reference.py
	$(PY) tests/bench/bench_trace_import.py
	$(PY) tests/bench/bench_batch.py
	$(PY) tests/bench/bench_checker_scale.py --out docs

# every method's speed against its accuracy, the specialised vs uber trees and per-pixel nodes
# against Cycles time as lights are added, nodes and compile time of light placements:
# docs/chart-*.png with the raw numbers beside them (docs/chart-*.csv); several minutes.
# The checker's scaling chart (docs/chart-scaling.png) is make bench's last step.
chart: $(STAMP) bytecode osmesa
	$(PY) tests/bench/chart.py --out docs
	$(PY) tests/bench/bench_per_draw_nodes.py --out docs

# every method over the edge cases of presets/stability: docs/stability.md (and .csv)
stability: $(STAMP) osmesa
	$(PY) tests/bench/stability.py --out docs

# the user guide's figures (docs/figures/*.png), rendered headless from the factory startup file
figures: $(STAMP)
	$(PY) docs/figures/make_figures.py --out docs/figures

# the extension zip, built and validated by Blender's own blender_ext.py (standard library only):
# no venv; tools/build_extension.py finds the tool in $(BLENDER_EXT), a Blender binary or a bpy install
DIST ?= dist
extension:
	$(PYTHON) tools/build_extension.py --output-dir $(DIST)

# the asset library: dist/gl_lighting_assets.blend (every bundled GL material an asset, in a catalog per
# presets file, previewed with the GL look) and dist/blender_assets.cats.txt; docs/libraries.md
assets: $(STAMP)
	$(PY) tools/build_assets.py --out $(DIST)

clean:
	rm -rf $(VENV) build dist
