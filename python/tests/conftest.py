"""Shared fixtures: the clone's paths and small cases (a few tenths of a
second of the compression test of cases/compression_case1.json, so that the
suite stays fast)."""

import json
import os

import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("SPHSOIL_BUILD_DIR") or os.path.join(ROOT, "build")
SPHSOIL_BIN = os.environ.get("SPHSOIL_BIN") or os.path.join(BUILD, "sphsoil")
CASES = os.path.join(ROOT, "cases")
PKG = os.path.join(ROOT, "python")

# The package under test is this clone's python/: first on sys.path here and
# on PYTHONPATH for the processes the tests start (pool and Dask workers).
if sys.path[:1] != [PKG]:
    sys.path.insert(0, PKG)
_pp = os.environ.get("PYTHONPATH", "")
if PKG not in _pp.split(os.pathsep):
    os.environ["PYTHONPATH"] = PKG + (os.pathsep + _pp if _pp else "")


def compression_case(duration, frame_interval=0.05, series_interval=None):
    """compression_case1.json shortened to duration seconds of platen
    travel, as a dict."""
    with open(os.path.join(CASES, "compression_case1.json"), encoding="utf-8") as f:
        doc = json.load(f)
    stage = doc["stages"][0]
    stage["duration"] = duration
    stage["output"]["frame_interval"] = frame_interval
    if series_interval is not None:
        stage["output"]["series_interval"] = series_interval
    return doc


@pytest.fixture(scope="session")
def sphsoil_bin():
    if not os.access(SPHSOIL_BIN, os.X_OK):
        pytest.fail(f"{SPHSOIL_BIN} is not built (run make first)")
    return SPHSOIL_BIN


@pytest.fixture(scope="session")
def short_case_file(tmp_path_factory):
    """0.3 s of compression case 1 (about 1700 steps) as a file."""
    path = tmp_path_factory.mktemp("cases") / "compression_short.json"
    path.write_text(json.dumps(compression_case(0.3)))
    return str(path)


@pytest.fixture
def clean_env():
    """os.environ without the variables that choose the library."""
    env = dict(os.environ)
    env.pop("SPHSOIL_LIBRARY", None)
    return env


def need(module):
    """Import an optional module (distributed, matplotlib): a skip when it is
    missing, a failure under CI, which installs it."""
    if os.environ.get("CI"):
        return __import__(module)
    return pytest.importorskip(module)
