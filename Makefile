# swarmplan: `make demo` plans every scenario into outputs/, `make test` runs the test suite.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: install test demo bench bench-peers bench-optimum bench-gain bench-turning fuzz docs clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/python bench/warm_up.py  # compiles the numba kernels now, not in the first run (about 18 s of CPU)
	@touch $(STAMP)

install: $(STAMP)

test: install
	$(BIN)/python -m pytest
	$(BIN)/swarmplan check scenarios/ --cache-dir outputs/roadmaps

# Exit code 1 means "some robot could not be planned", which some shipped scenarios expect.
# Each plan is also exported (outputs/<name>/trajectories.csv and outputs/<name>/ros/<robot>.yaml);
# the output folder is the scenario's name, which is each shipped file's name.
demo: install
	@set -e; for f in scenarios/*.yaml; do \
	  echo "== $$f"; \
	  $(BIN)/swarmplan run "$$f" --quiet || [ $$? -eq 1 ]; \
	  plan=outputs/$$(basename "$$f" .yaml)/plan.json; \
	  $(BIN)/swarmplan export "$$plan" --format csv; \
	  $(BIN)/swarmplan export "$$plan" --format ros; \
	done
	@echo "== capacity study of scenarios/hall-capacity.yaml (small: 2 sizes, 3 trials each)"
	$(BIN)/swarmplan capacity scenarios/hall-capacity.yaml --sizes 4,12 --trials 3 --quiet

# The fleet-scale cases of issue #21 (warehouse map, 100 to 1000 robots, lattice and PRM) take the longest.
bench: install
	$(BIN)/python bench/run.py
	$(BIN)/python bench/capacity.py
	$(BIN)/python bench/warehouse.py --robots 100,200,500,1000 --roadmap lattice --run
	$(BIN)/python bench/warehouse.py --robots 100,200,500,1000 --roadmap prm --run

bench-peers: install
	$(BIN)/python bench/peers.py

# Path lengths against the exact optimum of a translating robot (issue #20's baseline).
bench-optimum: install
	$(BIN)/python bench/optimum.py

# Arrivals with straight moves against roadmap moves on the shipped scenarios, and planning times (issue #20).
bench-gain: install
	$(BIN)/python bench/gain.py

# Needless turning of rotating carts in a machining cell (issue #24): turning per cart, slow against fast turners.
bench-turning: install
	$(BIN)/python bench/turning.py
	$(BIN)/python bench/turning.py --cell bars --no-alone

# Random scenarios through run, validate and render; failing ones are written to outputs/fuzz/.
# More: make fuzz FUZZ_ARGS="--cases 10000 --start 3000".
FUZZ_ARGS ?= --cases 3000
fuzz: install
	$(BIN)/python tests/fuzz/run.py $(FUZZ_ARGS)

clean:
	rm -rf build *.egg-info .pytest_cache .hypothesis
	find outputs -mindepth 1 ! -name README.md -exec rm -rf {} +

# The pictures shown in README.md.
docs: install
	$(BIN)/swarmplan run scenarios/paper-case-4.yaml --quiet --out outputs/docs-paper-case-4 --dpi 70 --frames 80
	cp outputs/docs-paper-case-4/snapshots.png docs/paper-case-4-snapshots.png
	cp outputs/docs-paper-case-4/animation.gif docs/paper-case-4.gif
	$(BIN)/swarmplan run scenarios/trade-places.yaml --quiet --out outputs/docs-trade-places --no-gif
	cp outputs/docs-trade-places/snapshots.png docs/trade-places-snapshots.png
	$(BIN)/swarmplan capacity scenarios/hall-capacity.yaml --trials 6 --out outputs/docs-hall-capacity --quiet
	cp outputs/docs-hall-capacity/capacity.png docs/hall-capacity.png
