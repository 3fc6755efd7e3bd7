#!/bin/sh
# Copy the files `revsub view` serves from the npm install of web/ (run `npm ci` in web/ first;
# `make three` does both) into DEST (default revsub/view/static/vendor/three). The copies are
# committed so that a clone or a wheel needs no Node.js; tests/test_view.py checks that they are
# byte for byte the files of the version web/package-lock.json pins.
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
SRC="$HERE/node_modules/three"
DEST=${DEST:-"$HERE/../revsub/view/static/vendor/three"}
mkdir -p "$DEST/addons/controls"
cp "$SRC/build/three.module.js" "$SRC/build/three.core.js" "$SRC/LICENSE" "$DEST/"
cp "$SRC/examples/jsm/controls/OrbitControls.js" "$DEST/addons/controls/"
node -e 'process.stdout.write(require(process.argv[1]).version + "\n")' "$SRC/package.json" > "$DEST/VERSION"
