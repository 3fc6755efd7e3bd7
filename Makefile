# Quick start: `make demo` and `make test`. Both create .venv from python3 and install pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# the last file web/vendor.sh writes: three.js for `revsub view` is installed
THREE := revsub/view/static/vendor/three/VERSION
PIP := $(PY) -m pip --disable-pip-version-check -q

.PHONY: demo docs test bench lint clean vsix peers bench-peers three chromium chromium-if-root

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

test: $(STAMP) $(THREE) chromium-if-root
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
	$(PY) benchmarks/shell_speed.py
	$(PY) benchmarks/scaling.py
	$(PY) benchmarks/svg_import.py
	$(PY) benchmarks/brep_speed.py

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

# Debian's chromium for the browser tests of `revsub view` (tests/test_view_browser.py; Playwright,
# of the [test] extra, drives it as it is). `make chromium` installs it with apt-get (as root, else
# through sudo), running `apt-get update` first if the install fails (a fresh container has no
# package lists), and fails if it cannot. `make test` runs the same install only where it needs
# no password (as root: CI, a container) and goes on without it if it fails; elsewhere it says
# how. Without a browser the browser tests are skipped, saying so, unless REVSUB_REQUIRE_BROWSER=1
# (.ci/run sets it): then they fail. REVSUB_CHROMIUM names another Chromium to test with.
CHROMIUM := /usr/bin/chromium
APT_INSTALL := env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium
chromium:
	@test -x $(CHROMIUM) || { \
	  command -v apt-get >/dev/null 2>&1 || { echo "revsub: no apt-get here: install Chromium yourself and set REVSUB_CHROMIUM to it"; exit 1; }; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  echo "revsub: installing Debian's chromium for the browser tests of revsub view (apt-get)"; \
	  $$SUDO $(APT_INSTALL) || { $$SUDO apt-get update -q && $$SUDO $(APT_INSTALL); }; }

chromium-if-root:
	@if test -x $(CHROMIUM) || [ -n "$$REVSUB_CHROMIUM" ]; then :; \
	elif [ "$$(id -u)" = 0 ]; then $(MAKE) --no-print-directory chromium || \
	  echo "revsub: chromium could not be installed: the browser tests of revsub view will be skipped, saying so"; \
	else echo "revsub: no $(CHROMIUM): the browser tests of revsub view will be skipped, saying so (make chromium installs it, with sudo)"; fi

clean:
	rm -rf $(VENV) out build *.egg-info
