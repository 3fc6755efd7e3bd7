#!/bin/sh
# Copy the files `revsub view` serves from the npm install of web/ (run `npm ci` in web/ first;
# the Makefile does both) into DEST (default revsub/view/static/vendor/three, git-ignored; a
# wheel built afterwards carries them). VERSION is written last: the Makefile's mark that the
# copy is complete. tests/test_view.py checks the files against a fresh `npm ci`.
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
SRC="$HERE/node_modules/three"
DEST=${DEST:-"$HERE/../revsub/view/static/vendor/three"}
mkdir -p "$DEST/addons/controls"
cp "$SRC/build/three.module.js" "$SRC/build/three.core.js" "$SRC/LICENSE" "$DEST/"
cp "$SRC/examples/jsm/controls/OrbitControls.js" "$DEST/addons/controls/"
node -e 'process.stdout.write(require(process.argv[1]).version + "\n")' "$SRC/package.json" > "$DEST/VERSION"
