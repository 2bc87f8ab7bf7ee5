# Two commands do all the set-up on a fresh machine (Python 3.11 is needed):
#   make demo   the main job on the bundled sample scene
#   make test   the whole suite, on Blender 5.0 and on Blender 4.2 LTS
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

demo: .venv-bpy5.0/installed
	.venv-bpy5.0/bin/python -m addon demo

test: $(addprefix test-,$(BLENDERS))

# One Blender version alone: make test-5.0 or make test-4.2 (pytest options in PYTEST_ARGS).
$(addprefix test-,$(BLENDERS)): test-%: .venv-bpy%/installed
	.venv-bpy$*/bin/python -m pytest $(PYTEST_ARGS)

clean:
	rm -rf .venv-bpy* out build
