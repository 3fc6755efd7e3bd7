# Quick start: `make demo` and `make test`. Both create .venv from python3 and install pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# the last file web/vendor.sh writes: three.js for `revsub view` is installed
THREE := revsub/view/static/vendor/three/VERSION
PIP := $(PY) -m pip --disable-pip-version-check -q

.PHONY: demo docs test bench lint clean vsix peers bench-peers three chromium

$(STAMP): pyproject.toml constraints.txt
	@echo "revsub: creating $(VENV) with $$($(PYTHON) --version)"
	@$(PYTHON) -m venv $(VENV)
	@echo "revsub: installing pip and the build tools"
	@$(PIP) install --upgrade pip
	@echo "revsub: installing revsub with the pinned dependencies of constraints.txt (a few minutes the first time)"
	@PYTHONWARNINGS=ignore $(PIP) install -c constraints.txt -e ".[test,cad]"
	@# an editable install compiles nothing, and PYTHONDONTWRITEBYTECODE may be set: compile revsub
	@# once, as pip does for a wheel, so that a command does not compile its modules every run
	@$(PY) -m compileall -q revsub
	@touch $(STAMP)
	@echo "revsub: $(VENV) is ready"

# Everything goes into out/: a fresh clone stays clean.
demo: $(STAMP) $(THREE)
	$(PY) examples/demo.py out

# Refresh the pictures and the accuracy report that the README and docs/ show.
docs: $(STAMP) $(THREE)
	$(PY) examples/demo.py out --docs

test: $(STAMP) $(THREE)
	$(PY) -m ruff check .
	$(PY) -m pytest -n auto

bench: $(STAMP) $(THREE)
	$(PY) benchmarks/run.py
	$(PY) benchmarks/pipeline.py
	$(PY) benchmarks/render.py
	$(PY) benchmarks/kernel_speed.py
	$(PY) benchmarks/text_formats.py
	$(PY) benchmarks/parser_speed.py
	$(PY) benchmarks/profile_items.py
	$(PY) benchmarks/sweep_speed.py
	$(PY) benchmarks/view.py
	$(PY) benchmarks/booleans.py
	$(PY) benchmarks/scaling.py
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

# three.js for `revsub view`: the version that web/package.json and web/package-lock.json pin,
# installed by `npm ci` and copied into revsub/view/static/vendor/three/ (git-ignored; a wheel
# built afterwards carries it, so `pip install` of the wheel needs no Node.js). `make demo`,
# `make test` and `make docs` run this step first. To move to another version: edit
# web/package.json, run `cd web && npm install --package-lock-only`, then `make three`.
$(THREE): web/package.json web/package-lock.json web/vendor.sh
	@command -v npm >/dev/null 2>&1 || { echo "revsub: installing three.js for revsub view needs Node.js and npm (https://nodejs.org)"; exit 1; }
	@echo "revsub: installing three.js $$(sed -n 's/.*"three": "\(.*\)".*/\1/p' web/package.json) from web/package-lock.json (npm ci)"
	@cd web && npm ci --no-audit --no-fund --loglevel=error
	@sh web/vendor.sh

three:
	@rm -f $(THREE)
	@$(MAKE) --no-print-directory $(THREE)

# Debian's chromium for the browser tests of `revsub view` (tests/test_view_browser.py, which
# are skipped, saying so, without it); Playwright (the [test] extra) drives it as it is.
chromium:
	@test -x /usr/bin/chromium || { if [ "$$(id -u)" = 0 ]; then apt-get install -y chromium; \
	else sudo apt-get install -y chromium; fi; }

clean:
	rm -rf $(VENV) out build *.egg-info
