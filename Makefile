# Two commands do all the set-up on a fresh machine (Python 3.11 is needed):
#   make demo   the main job on the bundled sample scene
#   make test   the whole suite, on Blender 5.0 and on Blender 4.2 LTS
# and, for developers, make bench: every benchmark of bench/ at quick sizes.
PYTHON ?= python3.11
BLENDERS := 5.0 4.2
.PHONY: demo test $(addprefix test-,$(BLENDERS)) farm bench clean
.DEFAULT_GOAL := demo

# A venv per Blender version, rebuilt when its pinned requirements change (each also has
# the command line's farm, requirements/farm.txt: Dask; the extension never imports it).
.venv-bpy%/installed: requirements/bpy-%.txt requirements/colour.txt requirements/farm.txt
	$(PYTHON) -m venv .venv-bpy$*
	.venv-bpy$*/bin/python -m pip install --quiet --disable-pip-version-check -r $<
	touch $@

# render / compare / shade --workers N or --scheduler ADDRESS (docs/farm.md).
farm: $(addsuffix /installed,$(addprefix .venv-bpy,$(BLENDERS)))

# Every benchmark of bench/ once, at quick sizes, on Blender 5.0: a few minutes, to see
# that each still runs and roughly what it gives. docs/benchmarks.md has each one's full
# command and the numbers it printed; written files go to out/bench (explorer: Chromium).
# Not run here: bench/bench_fused_kernel.py, which needs numba (not a dependency).
BENCH_PYTHON := .venv-bpy5.0/bin/python
bench: .venv-bpy5.0/installed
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

demo: .venv-bpy5.0/installed
	.venv-bpy5.0/bin/python -m addon demo

test: $(addprefix test-,$(BLENDERS))

# One Blender version alone: make test-5.0 or make test-4.2 (pytest options in PYTEST_ARGS).
$(addprefix test-,$(BLENDERS)): test-%: .venv-bpy%/installed
	.venv-bpy$*/bin/python -m pytest $(PYTEST_ARGS)

clean:
	rm -rf .venv-bpy* out build
