#!/bin/sh
# Install what libsphsoil needs on Debian 12 (run as root, or with sudo):
# the C build, the test suites, clang-format (14) for `make format-check`, and
# the Python package's (python/) numpy, pytest, Dask distributed, matplotlib,
# venv and pip.
set -eu
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
EXTRA=""
# --with-browser: also Debian's chromium, for `make test-web`;
# --with-paraview: also ParaView's pvpython, for `make test-paraview` (CI uses both)
for opt in "$@"; do
  case "$opt" in
    --with-browser) EXTRA="$EXTRA chromium" ;;
    --with-paraview) EXTRA="$EXTRA python3-paraview" ;;
    *) echo "install-deps.sh: unknown option $opt (--with-browser, --with-paraview)" >&2; exit 1 ;;
  esac
done
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential pkg-config clang-format \
  libgsl-dev libhdf5-dev hdf5-tools libcjson-dev libmicrohttpd-dev check \
  libcairo2-dev libfontconfig-dev fonts-dejavu-core python3 curl ca-certificates \
  python3-numpy python3-pytest python3-distributed python3-matplotlib python3-venv python3-pip \
  $EXTRA >/dev/null
echo "dependencies installed"
