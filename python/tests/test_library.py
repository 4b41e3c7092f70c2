"""How the package finds libsphsoil (SPHSOIL_LIBRARY, the clone's build
tree, the system) and checks its version and schema on import; `pip install
./python` into a venv of Debian's python3 with --system-site-packages."""

import os
import re
import shutil
import subprocess
import sys
import types

import pytest

import sphsoil
from sphsoil import _lib
from conftest import BUILD, ROOT

PY = sys.executable
PKG = os.path.join(ROOT, "python")


def header_macro(name):
    with open(os.path.join(ROOT, "include", "sphsoil.h"), encoding="utf-8") as f:
        return int(re.search(rf"#define {name} (\d+)", f.read()).group(1))


def run_py(code, env, cwd):
    return subprocess.run([PY, "-c", code], env=env, cwd=cwd, capture_output=True, text=True)


def test_versions_are_the_header_s():
    major, minor, patch = (header_macro(f"SPHSOIL_VERSION_{k}") for k in ("MAJOR", "MINOR", "PATCH"))
    assert sphsoil.library_version_number == major * 10000 + minor * 100 + patch
    assert sphsoil.library_version == f"{major}.{minor}.{patch}"
    assert sphsoil.schema_version == header_macro("SPHSOIL_SCHEMA_VERSION")
    assert sphsoil.__version__ == sphsoil.library_version


def fake_library(number, schema):
    return types.SimpleNamespace(
        sphsoil_version_number=lambda: number,
        sphsoil_version_string=lambda: f"{number // 10000}.{number // 100 % 100}.{number % 100}".encode(),
        sphsoil_schema_version=lambda: schema,
    )


def test_version_and_schema_checks_refuse_a_mismatch():
    ok = _lib.REQUIRED_MAJOR * 10000 + _lib.REQUIRED_MINOR * 100
    assert _lib._check_versions(fake_library(ok + 7, _lib.REQUIRED_SCHEMA), "x")[1] == ok + 7
    assert _lib._check_versions(fake_library(ok + 300, _lib.REQUIRED_SCHEMA), "x")[1] == ok + 300
    with pytest.raises(sphsoil.LibraryNotFound, match="needs 0.x"):
        _lib._check_versions(fake_library(ok + 10000, _lib.REQUIRED_SCHEMA), "x")
    with pytest.raises(sphsoil.LibraryNotFound, match="schema_version 2"):
        _lib._check_versions(fake_library(ok, 2), "x")


def test_the_build_tree_is_found_in_place(clean_env, tmp_path):
    if BUILD != os.path.join(ROOT, "build"):
        pytest.skip(f"the build is in {BUILD}, not the clone's build/")
    clean_env["PYTHONPATH"] = PKG
    p = run_py("import sphsoil; print(sphsoil.library_path)", clean_env, str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == os.path.join(BUILD, "libsphsoil.so")


def test_sphsoil_library_chooses_and_does_not_fall_back(clean_env, tmp_path):
    copy = tmp_path / "libsphsoil.so.0"
    shutil.copy(os.path.join(BUILD, "libsphsoil.so"), copy)
    clean_env["PYTHONPATH"] = PKG
    clean_env["SPHSOIL_LIBRARY"] = str(copy)
    p = run_py("import sphsoil; print(sphsoil.library_path)", clean_env, str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == str(copy)
    clean_env["SPHSOIL_LIBRARY"] = str(tmp_path)  # a directory holding it
    p = run_py("import sphsoil; print(sphsoil.library_path)", clean_env, str(tmp_path))
    assert p.stdout.strip() == str(copy)
    clean_env["SPHSOIL_LIBRARY"] = str(tmp_path / "elsewhere.so")
    p = run_py("import sphsoil", clean_env, str(tmp_path))
    assert p.returncode != 0
    assert "elsewhere.so (SPHSOIL_LIBRARY): no such file" in p.stderr
    assert "build tree" not in p.stderr  # nothing else was tried


def test_a_copy_outside_the_clone_finds_the_system_library(clean_env, tmp_path):
    # the package alone (no build tree next to it, no install record), and
    # the library where `make install` puts it, reached by the loader
    shutil.copytree(os.path.join(PKG, "sphsoil"), tmp_path / "site" / "sphsoil",
                    ignore=shutil.ignore_patterns("__pycache__", "_install_info.py"))
    prefix_lib = tmp_path / "prefix" / "lib"
    prefix_lib.mkdir(parents=True)
    shutil.copy(os.path.join(BUILD, "libsphsoil.so"), prefix_lib / "libsphsoil.so.0")
    clean_env["PYTHONPATH"] = str(tmp_path / "site")
    clean_env["LD_LIBRARY_PATH"] = str(prefix_lib)
    code = "import sphsoil; print(sphsoil.library_path, sphsoil.MaterialPoint({'model': 'elastic', 'young': 1e7, 'poisson': 0.3, 'density': 1800}).yield_value)"
    p = run_py(code, clean_env, str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[0] == "libsphsoil.so.0"
    installed = [c for _, c in _lib.candidates() if c.startswith("/") and os.path.exists(c)
                 and not c.startswith(BUILD)]
    if installed:
        pytest.skip(f"a system copy exists ({installed[0]}): the not-found message is not reachable")
    del clean_env["LD_LIBRARY_PATH"]
    p = run_py("import sphsoil", clean_env, str(tmp_path))
    assert p.returncode != 0 and "LibraryNotFound: libsphsoil not found; tried:" in p.stderr
    assert "/usr/local/lib/libsphsoil.so.0 (system): no such file" in p.stderr
    assert "SPHSOIL_LIBRARY" in p.stderr


def test_pip_install_into_a_venv_with_the_system_numpy(clean_env, tmp_path):
    # docs/python.md has `venv/bin/pip install ./python`; the venv here is
    # made without its own pip (ensurepip takes 10 s) and the system's pip
    # installs into it: the same pip, the same build
    venv = tmp_path / "venv"
    subprocess.run([PY, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)],
                   check=True)
    vpy = str(venv / "bin" / "python")
    p = subprocess.run([PY, "-m", "pip", "--python", vpy, "install", "--no-index",
                        "--no-cache-dir", PKG], capture_output=True, text=True, cwd=str(tmp_path))
    assert p.returncode == 0, p.stdout + p.stderr
    clean_env.pop("PYTHONPATH", None)
    code = ("import sphsoil, numpy; from sphsoil import _install_info as i; "
            "print(sphsoil.__file__); print(sphsoil.library_path); print(i.BUILD_DIR); "
            "print(numpy.__file__)")
    p = subprocess.run([vpy, "-c", code], capture_output=True, text=True, cwd=str(tmp_path),
                       env=clean_env)
    assert p.returncode == 0, p.stderr
    pkg_file, lib_path, build_dir, numpy_file = p.stdout.split()
    assert pkg_file.startswith(str(venv))
    assert lib_path == os.path.join(BUILD, "libsphsoil.so") and build_dir == BUILD
    assert numpy_file.startswith("/usr/lib/python3")  # Debian's numpy
    assert not os.path.exists(os.path.join(PKG, "sphsoil", "_install_info.py"))
