#!/bin/sh
# make test-paraview: the XDMF sidecars of two short runs opened headless in
# ParaView (pvpython scripts/check_xdmf.py: every reader, every time step,
# points, cells and arrays).  Exits 0 with "SKIP" when pvpython is missing
# (Debian: python3-paraview; ./scripts/install-deps.sh --with-paraview).
set -eu
BIN=${SPHSOIL_BIN:-build/sphsoil}
if ! command -v pvpython >/dev/null 2>&1; then
  echo "test-paraview: SKIP (no pvpython)"
  exit 0
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for c in compression_case1 gravity_column; do
  "$BIN" run "cases/$c.json" -o "$dir/$c.h5" --threads 2 --quiet >/dev/null
  echo "test-paraview: $c"
  # the Xdmf3 readers' "Skipping unrecognized array type" lines are expected
  # (scripts/check_xdmf.py explains them) and left out
  if ! pvpython scripts/check_xdmf.py "$dir/$c.xmf" >"$dir/log" 2>&1; then
    cat "$dir/log"
    echo "test-paraview: FAILED on $c"
    exit 1
  fi
  grep -v "Skipping unrecognized array type" "$dir/log" || true
done
echo "test-paraview: OK"
