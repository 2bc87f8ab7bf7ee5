# Two commands do all the set-up on a fresh machine (Python 3.11 and 3.13 are needed):
#   make demo   the main job on the bundled sample scene
#   make test   the whole suite, on every tested Blender (BLENDERS below)
# and, for developers, make bench: every benchmark of bench/ at quick sizes.
#
# The tested Blenders: the manifest's minimum (4.5 LTS), each maintained LTS and the newest
# release. A new Blender is one line here (its Python) and one requirements/bpy-X.Y.txt.
BLENDERS := 4.5 5.2 5.3
PYTHON_4.5 := 3.11
PYTHON_5.2 := 3.13
PYTHON_5.3 := 3.13
# The Blender of make demo, make bench and the documented commands: the newest.
MAIN_BLENDER := 5.3
.PHONY: demo test $(addprefix test-,$(BLENDERS)) farm bench clean
.DEFAULT_GOAL := demo

# pythonX.Y from PATH, or pyenv's installed X.Y when PATH only has pyenv's shim for it.
find_python = $(firstword $(foreach p,python$(1) $(wildcard $(HOME)/.pyenv/versions/$(1)*/bin/python$(1)),$(shell $(p) -c '' >/dev/null 2>&1 && echo $(p))) python$(1))

# A venv per Blender version, rebuilt when its pinned requirements change (each also has
# the command line's farm, requirements/farm.txt: Dask; the extension never imports it).
.venv-bpy%/installed: requirements/bpy-%.txt requirements/test.txt requirements/farm.txt
	$(call find_python,$(PYTHON_$*)) -m venv .venv-bpy$*
	.venv-bpy$*/bin/python -m pip install --quiet --disable-pip-version-check -r $<
	touch $@

# render / compare / shade --workers N or --scheduler ADDRESS (docs/farm.md).
farm: $(addsuffix /installed,$(addprefix .venv-bpy,$(BLENDERS)))

# Every benchmark of bench/ once, at quick sizes, on the main Blender: a few minutes, to see
# that each still runs and roughly what it gives. docs/benchmarks.md has each one's full
# command and the numbers it printed; written files go to out/bench (explorer: Chromium).
# Not run here: bench/bench_fused_kernel.py, which needs numba (not a dependency).
BENCH_PYTHON := .venv-bpy$(MAIN_BLENDER)/bin/python
bench: .venv-bpy$(MAIN_BLENDER)/installed
	$(BENCH_PYTHON) bench/bench_blender_internal.py
	$(BENCH_PYTHON) bench/bench_precision.py --points 20000
	$(BENCH_PYTHON) bench/bench_fit.py --repeats 1
	$(BENCH_PYTHON) bench/bench_raycast.py --points 100000 --sizes 10000 --repeat 1
	$(BENCH_PYTHON) bench/bench_software_pass.py --sizes 10000 --repeat 1 --bake-max 10000 --scenes 10x1000
	$(BENCH_PYTHON) bench/bench_geometry_nodes.py --sizes 10000 --repeat 1 --objects 20 --object-vertices 100
	$(BENCH_PYTHON) bench/bench_panel.py --vertices 10000 --objects 10 --repeat 1
	$(BENCH_PYTHON) bench/bench_raster.py --repeat 1
	$(BENCH_PYTHON) bench/bench_nodegroups.py --no-eevee --size 64 --samples 4
	$(BENCH_PYTHON) bench/bench_blender_internal_eevee.py
	$(BENCH_PYTHON) bench/bench_display.py --size 64x48 --count 4 --repeats 1
	$(BENCH_PYTHON) bench/bench_time_vs_error.py --models blinn_phong --levels 0-2 --repeats 1 --resolution 96x72 --output out/bench
	$(BENCH_PYTHON) bench/bench_farm.py --resolution 64x48 --samples 4 --repeats 1
	$(BENCH_PYTHON) bench/bench_explorer.py --seconds 0.2

demo: .venv-bpy$(MAIN_BLENDER)/installed
	.venv-bpy$(MAIN_BLENDER)/bin/python -m addon demo

# Every venv first: a suite also opens, in a newer Blender, files the oldest one saved.
test: $(addsuffix /installed,$(addprefix .venv-bpy,$(BLENDERS))) $(addprefix test-,$(BLENDERS))

# One Blender version alone: make test-5.3, make test-4.5, ... (pytest options in PYTEST_ARGS).
$(addprefix test-,$(BLENDERS)): test-%: .venv-bpy%/installed
	.venv-bpy$*/bin/python -m pytest $(PYTEST_ARGS)

clean:
	rm -rf .venv-bpy* out build

# Every image and number of the docs, remade from the current code with the main Blender
# (docs/tools/make_docs.py; a few minutes: Cycles renders and the time-against-error run).
# Phony: a folder named docs exists, which make would otherwise take as the target, done.
.PHONY: docs
docs: .venv-bpy$(MAIN_BLENDER)/installed
	.venv-bpy$(MAIN_BLENDER)/bin/python docs/tools/make_docs.py
