#!/bin/sh
# Install the peers of benchmarks/peers.py into the repository's git-ignored .peers/ (idempotent):
#   - OpenSCAD, Debian's package (apt-get; needs root or sudo);
#   - Blender as the bpy module in its own venv .peers/bpy-venv (bpy wheels exist for one
#     Python minor version each: bpy 5.0.x needs Python 3.11; set BPY_PYTHON to such a Python).
# build123d is not installed here: it is in the project's own venv (`make` installs the [cad]
# extra). Usage: sh benchmarks/peers/install.sh   (from anywhere; ~1 GB for bpy)
set -eu
BPY_VERSION="${BPY_VERSION:-5.0.1}"
BPY_PYTHON="${BPY_PYTHON:-python3}"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
PEERS="$ROOT/.peers"
mkdir -p "$PEERS"

if command -v openscad >/dev/null 2>&1; then
    echo "openscad: $(openscad --version 2>&1 | head -n 1)"
else
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update
    $SUDO apt-get install -y openscad
fi

VENV="$PEERS/bpy-venv"
if "$VENV/bin/python" -c "import bpy, sys; sys.exit(bpy.app.version_string != '$BPY_VERSION')" \
        >/dev/null 2>&1; then
    echo "bpy: $BPY_VERSION in $VENV"
else
    "$BPY_PYTHON" -m venv "$VENV"
    "$VENV/bin/python" -m pip install -q --upgrade pip
    "$VENV/bin/python" -m pip install -q "bpy==$BPY_VERSION"
    "$VENV/bin/python" -c "import bpy; print('bpy:', bpy.app.version_string, 'in $VENV')"
fi
