# warehouse-ops: `make demo`, `make test`, `make bench` set everything up on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean browser docs

# make demo compares the catalogue's demo entries (warehouse_ops/catalogue.py, demo=True; the first routing and
# slotting policies are the baseline), read when the demo runs; e.g. make demo DEMO_ROUTING=astar,astar-reserve.
DEMO_ROUTING ?= $(shell $(BIN)/python -m warehouse_ops.catalogue demo routing)
DEMO_SLOTTING ?= $(shell $(BIN)/python -m warehouse_ops.catalogue demo slotting)
DEMO_REPLICATIONS ?= 5

$(STAMP): pyproject.toml Makefile
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[all,dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/warehouse-ops compare scenarios/demo.yaml --routing $(DEMO_ROUTING) --slotting $(DEMO_SLOTTING) \
	  --replications $(DEMO_REPLICATIONS) --out reports/demo
	@echo "the warehouse-ops command is in $(BIN): . $(BIN)/activate puts it on your PATH"

test: $(STAMP) browser
	$(BIN)/python -m pytest -n 2 tests

# tests/test_browser.py opens the reports in headless chromium through chromedriver. Without them the browser
# tests skip (saying how to install them); CI (CI=true, root) requires them, so make test installs them there.
browser:
	@if [ "$$CI" = true ] && ! { command -v chromedriver && { command -v chromium || command -v chromium-browser; }; } >/dev/null; \
	  then apt-get update && apt-get install -y chromium chromium-driver; fi

# pogema 1.4 pins old gymnasium/numpy: it gets a venv of its own, made once (for benchmarks/pogema_speed.py).
# make bench QUICK=1: every benchmark in a short pass (--quick); make bench FULL=1: the benchmarks that have
# a longer, published-protocol pass run it (--full: the lifelong table over POGEMA's 128 seeds).
bench: $(STAMP)
	test -f .venv-pogema/.installed || { test -x .venv-pogema/bin/python || $(PY) -m venv .venv-pogema; \
	  .venv-pogema/bin/python -m pip install -q pogema==1.4.0 && touch .venv-pogema/.installed; }
	$(BIN)/python benchmarks/run_all.py $(if $(QUICK),--quick) $(if $(FULL),--full)

# The documentation site, offline, into site/ (docs/hooks/reference.py generates its reference tables).
# NO_MKDOCS_2_WARNING: Material prints a notice about MkDocs 2 on every build otherwise.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict
	@echo "the site is in site/: open site/index.html"

clean:
	rm -rf $(VENV) reports/*/ .pytest_cache site
