"""The PEP 517 build backend of the sphsoil package (in-tree, standard
library only).

`pip install ./python` builds a wheel here without fetching anything: the
package is pure Python (ctypes over libsphsoil.so), so the wheel is a zip of
sphsoil/*.py, the metadata, and sphsoil/_install_info.py, which records
where this clone's build tree is so that the installed package finds the
library `make` built (SPHSOIL_BUILD_DIR at install time overrides it, e.g.
for `make BUILD=other`).  Editable installs (pip install -e) add a .pth file
that puts this directory on sys.path.
"""

import base64
import hashlib
import io
import os
import re
import tarfile
import zipfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # python/
NAME = "sphsoil"
SUMMARY = "Python access to libsphsoil, a 2D plane-strain SPH solver for Mohr-Coulomb soil"
REQUIRES_PYTHON = ">=3.9"
REQUIRES = ["numpy"]
EXTRAS = {"dask": ["distributed"], "plot": ["matplotlib"], "test": ["pytest"]}
TAG = "py3-none-any"


def _version():
    with open(os.path.join(HERE, NAME, "_lib.py"), encoding="utf-8") as f:
        return re.search(r'^PACKAGE_VERSION = "([^"]+)"', f.read(), re.M).group(1)


def _metadata():
    lines = [
        "Metadata-Version: 2.1",
        f"Name: {NAME}",
        f"Version: {_version()}",
        f"Summary: {SUMMARY}",
        f"Requires-Python: {REQUIRES_PYTHON}",
    ]
    lines += [f"Requires-Dist: {r}" for r in REQUIRES]
    for extra, reqs in EXTRAS.items():
        lines.append(f"Provides-Extra: {extra}")
        lines += [f'Requires-Dist: {r}; extra == "{extra}"' for r in reqs]
    return "\n".join(lines) + "\n"


def _install_info():
    build = os.environ.get("SPHSOIL_BUILD_DIR") or os.path.join(os.path.dirname(HERE), "build")
    return (
        '"""Written by the wheel build (python/_build/sphsoil_build.py): the build\n'
        'tree of the clone this package was installed from."""\n\n'
        f"BUILD_DIR = {os.path.abspath(build)!r}\n"
    )


def _package_files():
    pkg = os.path.join(HERE, NAME)
    for name in sorted(os.listdir(pkg)):
        if name.endswith(".py") and name != "_install_info.py":
            with open(os.path.join(pkg, name), "rb") as f:
                yield f"{NAME}/{name}", f.read()


def _dist_info():
    return f"{NAME}-{_version()}.dist-info"


def _wheel_name():
    return f"{NAME}-{_version()}-{TAG}.whl"


def _write_wheel(directory, files):
    path = os.path.join(directory, _wheel_name())
    di = _dist_info()
    files = list(files) + [
        (f"{di}/METADATA", _metadata().encode()),
        (f"{di}/WHEEL", f"Wheel-Version: 1.0\nGenerator: {NAME}_build\nRoot-Is-Purelib: true\n"
                        f"Tag: {TAG}\n".encode()),
    ]
    record = []
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for arc, data in files:
            z.writestr(arc, data)
            digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            record.append(f"{arc},sha256={digest},{len(data)}")
        record.append(f"{di}/RECORD,,")
        z.writestr(f"{di}/RECORD", "\n".join(record) + "\n")
    return os.path.basename(path)


# -- PEP 517 hooks ------------------------------------------------------------


def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def get_requires_for_build_editable(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    di = os.path.join(metadata_directory, _dist_info())
    os.makedirs(di, exist_ok=True)
    with open(os.path.join(di, "METADATA"), "w", encoding="utf-8") as f:
        f.write(_metadata())
    return _dist_info()


prepare_metadata_for_build_editable = prepare_metadata_for_build_wheel


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    files = list(_package_files())
    files.append((f"{NAME}/_install_info.py", _install_info().encode()))
    return _write_wheel(wheel_directory, files)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    # the package stays in python/ and finds ../build on its own
    return _write_wheel(wheel_directory, [(f"{NAME}_editable.pth", (HERE + "\n").encode())])


def build_sdist(sdist_directory, config_settings=None):
    base = f"{NAME}-{_version()}"
    path = os.path.join(sdist_directory, base + ".tar.gz")
    with tarfile.open(path, "w:gz") as t:
        for rel in ["pyproject.toml", "_build/sphsoil_build.py"] + [a for a, _ in _package_files()]:
            t.add(os.path.join(HERE, rel), arcname=f"{base}/{rel}")
        info = tarfile.TarInfo(f"{base}/PKG-INFO")
        data = _metadata().encode()
        info.size = len(data)
        t.addfile(info, io.BytesIO(data))
    return os.path.basename(path)
