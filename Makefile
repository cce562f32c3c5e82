# The two set-up commands of the README: `make reproduce` (the main job) and `make test` (the test suite).
# Both create .venv from environment.txt on first use.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: reproduce test lint docs heldout heldout-gmm
reproduce: $(STAMP)
	MUJOCO_GL=egl $(VENV)/bin/pistam reproduce --overwrite

test: $(STAMP)
	MUJOCO_GL=egl PISTAM_FAST=1 $(VENV)/bin/python -m pytest -q

# The headline on the held-out seeds (pistam.seeds.HELD_OUT_SEEDS), clean and under the realistic perturbations;
# its tables and report go to data/heldout/, which the README's held-out block is written from.
heldout: $(STAMP)
	MUJOCO_GL=egl $(VENV)/bin/pistam heldout --out data/heldout

# The same with the GMM π (θ and π on the mirror images, κ = 10, a random D0, the nominal world and no sensor
# filter, as it was measured with), into data/heldout-gmm/.
heldout-gmm: $(STAMP)
	MUJOCO_GL=egl $(VENV)/bin/pistam heldout --policy gmm --mirror both --theta-shrinkage 10 --prior random --rollin-world nominal --sensor-filter none --out data/heldout-gmm

lint: $(STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check . && $(VENV)/bin/lint-imports

# The documentation site (mkdocs.yml) into site/, offline; warnings (broken links among them) fail it.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

$(STAMP): environment.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -r environment.txt
	$(VENV)/bin/pip install -q -e .
	$(VENV)/bin/rerun analytics disable >/dev/null 2>&1 || true
	touch $(STAMP)
