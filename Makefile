# Quick start: `make demo` and `make test`. Both create .venv from python3 and install pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PIP := $(PY) -m pip --disable-pip-version-check -q

.PHONY: demo docs test bench lint clean vsix peers bench-peers

$(STAMP): pyproject.toml constraints.txt
	@echo "revsub: creating $(VENV) with $$($(PYTHON) --version)"
	@$(PYTHON) -m venv $(VENV)
	@echo "revsub: installing pip and the build tools"
	@$(PIP) install --upgrade pip
	@echo "revsub: installing revsub with the pinned dependencies of constraints.txt (a few minutes the first time)"
	@PYTHONWARNINGS=ignore $(PIP) install -c constraints.txt -e ".[test,cad]"
	@touch $(STAMP)
	@echo "revsub: $(VENV) is ready"

# Everything goes into out/: a fresh clone stays clean.
demo: $(STAMP)
	$(PY) examples/demo.py out

# Refresh the pictures and the accuracy report that the README and docs/ show.
docs: $(STAMP)
	$(PY) examples/demo.py out --docs

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) benchmarks/run.py
	$(PY) benchmarks/pipeline.py
	$(PY) benchmarks/render.py
	$(PY) benchmarks/kernel_speed.py
	$(PY) benchmarks/text_formats.py
	$(PY) benchmarks/parser_speed.py
	$(PY) benchmarks/svg_import.py

lint: $(STAMP)
	$(PY) -m ruff check .

# The peers of benchmarks/peers.py: Debian's openscad (apt) and Blender as bpy in .peers/bpy-venv.
peers:
	sh benchmarks/peers/install.sh

# revsub beside OpenSCAD, build123d and Blender at the same accuracy (about 15 minutes).
bench-peers: $(STAMP)
	$(PY) benchmarks/peers.py --no-million

# The VS Code extension (editors/vscode) as out/revsub-0.1.0.vsix; needs Node.js >= 20 and npm.
vsix:
	cd editors/vscode && npm ci --no-audit --no-fund && npm run package

clean:
	rm -rf $(VENV) out build *.egg-info
