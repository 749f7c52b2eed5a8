# Everything a fresh machine needs: `make report` and `make test` create the
# virtual environment, install scaralab with its test extra, and run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= report

.PHONY: report test bench bench-smoke clean golden

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/scaralab report --out $(OUT)

test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -n 2 -q

bench: $(STAMP)
	$(BIN)/python -m benchmarks

bench-smoke: $(STAMP)
	$(BIN)/python -m benchmarks --smoke

golden: $(STAMP)
	SCARALAB_REGENERATE_GOLDEN=1 MPLBACKEND=Agg $(BIN)/python -m pytest -q -k golden tests

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
