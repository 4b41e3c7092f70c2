"""Finding, loading and declaring libsphsoil (ctypes, ABI level).

The shared library is looked for, in this order:

1. ``SPHSOIL_LIBRARY``: a path to ``libsphsoil.so`` (or a directory holding
   it).  When it is set nothing else is tried, so a wrong value is an error
   rather than a silent fall-back to another copy.
2. The build tree of the clone the package came from: the directory recorded
   in ``sphsoil/_install_info.py`` when ``pip install ./python`` built the
   wheel, or, when the package is used in place (``PYTHONPATH=python``),
   ``../build`` relative to ``python/``.
3. The system: ``libsphsoil.so.0`` through the dynamic loader (its cache,
   ``LD_LIBRARY_PATH``), then ``PREFIX/lib`` of ``sys.prefix``,
   ``/usr/local`` and ``/usr`` (where ``make install`` puts it).

The library's version and case schema version are checked on load.
"""

import ctypes
import os
import sys
from ctypes import (
    CFUNCTYPE,
    POINTER,
    Structure,
    c_char_p,
    c_double,
    c_int,
    c_long,
    c_size_t,
    c_void_p,
)

#: Version of this package; the library must have the same major version and
#: at least this minor version (the calls declared below).
PACKAGE_VERSION = "0.1.0"
REQUIRED_MAJOR = 0
REQUIRED_MINOR = 1
#: The case schema version this package was written for.
REQUIRED_SCHEMA = 1

ENV_VAR = "SPHSOIL_LIBRARY"
_SONAME = "libsphsoil.so.0"


class LibraryNotFound(ImportError):
    """libsphsoil could not be found or loaded, or has the wrong version."""


def _dir_candidates(directory):
    return [os.path.join(directory, "libsphsoil.so"), os.path.join(directory, _SONAME)]


def _build_tree_dirs():
    dirs = []
    try:
        from . import _install_info  # written by the wheel build

        dirs.append(_install_info.BUILD_DIR)
    except ImportError:
        pass
    here = os.path.dirname(os.path.abspath(__file__))
    dirs.append(os.path.normpath(os.path.join(here, "..", "..", "build")))
    return dirs


def candidates():
    """The (source, path) pairs tried, in order."""
    env = os.environ.get(ENV_VAR)
    if env:
        if os.path.isdir(env):
            return [(ENV_VAR, p) for p in _dir_candidates(env)]
        return [(ENV_VAR, env)]
    out = []
    for d in _build_tree_dirs():
        out += [("build tree", p) for p in _dir_candidates(d)]
    out.append(("dynamic loader", _SONAME))
    for prefix in dict.fromkeys([sys.prefix, "/usr/local", "/usr"]):
        out.append(("system", os.path.join(prefix, "lib", _SONAME)))
    return out


def _load():
    # Passive OpenMP waits on shared machines, as the sphsoil program sets
    # them (docs/performance.md, "Loaded machines"): libgomp reads the policy
    # when it is loaded, that is, with the library below.
    if not any(k in os.environ for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "SPHSOIL_KEEP_OMP_ENV")):
        os.environ["OMP_WAIT_POLICY"] = "passive"
    tried = []
    for source, path in candidates():
        if os.sep in path and not os.path.exists(path):
            tried.append(f"  {path} ({source}): no such file")
            continue
        try:
            return ctypes.CDLL(path), path
        except OSError as e:
            tried.append(f"  {path} ({source}): {e}")
    raise LibraryNotFound(
        "libsphsoil not found; tried:\n"
        + "\n".join(tried)
        + f"\nBuild it with `make` in the clone, `make install` it, or set {ENV_VAR} "
        "to the path of libsphsoil.so."
    )


class Progress(Structure):
    """sphsoil_progress."""

    _fields_ = [
        ("time", c_double),
        ("end_time", c_double),
        ("fraction", c_double),
        ("dt", c_double),
        ("step", c_long),
        ("stage", c_int),
        ("nstages", c_int),
        ("kinetic_energy", c_double),
        ("wall_seconds", c_double),
    ]


PROGRESS_FN = CFUNCTYPE(c_int, POINTER(Progress), c_void_p)

_P = c_void_p  # opaque handles and double buffers are passed as addresses
_PP = POINTER(c_void_p)
_S = c_char_p
_DBL = c_void_p  # double * (a numpy array's address)

# name: (restype, argtypes)
_PROTOTYPES = {
    "sphsoil_status_string": (_S, [c_int]),
    "sphsoil_version_number": (c_int, []),
    "sphsoil_version_string": (_S, []),
    "sphsoil_schema_version": (c_int, []),
    # cases
    "sphsoil_case_from_json": (c_int, [_S, c_size_t, _S, _PP]),
    "sphsoil_case_from_file": (c_int, [_S, _PP]),
    "sphsoil_case_new": (c_int, [_PP]),
    "sphsoil_case_destroy": (None, [_P]),
    "sphsoil_case_set_number": (c_int, [_P, _S, c_double]),
    "sphsoil_case_set_string": (c_int, [_P, _S, _S]),
    "sphsoil_case_set_bool": (c_int, [_P, _S, c_int]),
    "sphsoil_case_set_array": (c_int, [_P, _S, POINTER(c_double), c_size_t]),
    "sphsoil_case_validate": (c_int, [_P]),
    "sphsoil_case_is_valid": (c_int, [_P]),
    "sphsoil_case_error_count": (c_size_t, [_P]),
    "sphsoil_case_error": (c_int, [_P, c_size_t, POINTER(_S), POINTER(_S)]),
    "sphsoil_case_errmsg": (_S, [_P]),
    "sphsoil_case_effective_json": (_S, [_P]),
    "sphsoil_case_summary": (_S, [_P]),
    "sphsoil_case_name": (_S, [_P]),
    "sphsoil_case_particle_count": (c_size_t, [_P]),
    "sphsoil_case_estimated_steps": (c_double, [_P]),
    "sphsoil_case_end_time": (c_double, [_P]),
    "sphsoil_case_reference_markdown": (_S, []),
    # simulations
    "sphsoil_sim_create": (c_int, [_P, _PP, ctypes.c_char_p, c_size_t]),
    "sphsoil_sim_destroy": (None, [_P]),
    "sphsoil_sim_errmsg": (_S, [_P]),
    "sphsoil_sim_set_threads": (c_int, [_P, c_int]),
    "sphsoil_sim_open_output": (c_int, [_P, _S]),
    "sphsoil_sim_close_output": (c_int, [_P]),
    "sphsoil_sim_advance": (c_int, [_P, c_double, c_long]),
    "sphsoil_sim_run": (c_int, [_P]),
    "sphsoil_sim_finished": (c_int, [_P]),
    "sphsoil_sim_request_stop": (None, [_P]),
    "sphsoil_sim_progress": (c_int, [_P, POINTER(Progress)]),
    "sphsoil_sim_set_progress_callback": (c_int, [_P, PROGRESS_FN, c_void_p, c_double]),
    "sphsoil_sim_time": (c_double, [_P]),
    "sphsoil_sim_step": (c_long, [_P]),
    "sphsoil_sim_dt": (c_double, [_P]),
    "sphsoil_sim_particle_count": (c_size_t, [_P]),
    "sphsoil_field_components": (c_int, [_S]),
    "sphsoil_field_count": (c_size_t, []),
    "sphsoil_field_name": (_S, [c_size_t]),
    "sphsoil_field_units": (_S, [_S]),
    "sphsoil_field_description": (_S, [_S]),
    "sphsoil_field_stored": (c_int, [_S]),
    "sphsoil_field_settable": (c_int, [_S]),
    "sphsoil_sim_get_field": (c_int, [_P, _S, _DBL, c_size_t]),
    "sphsoil_sim_set_field": (c_int, [_P, _S, _DBL, c_size_t]),
    "sphsoil_sim_series_count": (c_size_t, [_P]),
    "sphsoil_sim_series_name": (_S, [_P, c_size_t]),
    "sphsoil_sim_series_length": (c_size_t, [_P]),
    "sphsoil_sim_series_units": (_S, [_P, c_size_t]),
    "sphsoil_sim_series_description": (_S, [_P, c_size_t]),
    "sphsoil_sim_get_series": (c_int, [_P, _S, _DBL, c_size_t]),
    "sphsoil_sim_series_last": (c_int, [_P, _S, POINTER(c_double)]),
    "sphsoil_sim_stage_count": (c_size_t, [_P]),
    "sphsoil_sim_stage_info": (
        c_int,
        [_P, c_size_t, POINTER(c_double), POINTER(c_double), POINTER(_S)],
    ),
    "sphsoil_sim_stop_reason": (_S, [_P]),
    # results
    "sphsoil_result_open": (c_int, [_S, _PP, ctypes.c_char_p, c_size_t]),
    "sphsoil_result_close": (None, [_P]),
    "sphsoil_result_errmsg": (_S, [_P]),
    "sphsoil_result_case_json": (_S, [_P]),
    "sphsoil_result_version": (_S, [_P]),
    "sphsoil_result_stop_reason": (_S, [_P]),
    "sphsoil_result_particle_count": (c_size_t, [_P]),
    "sphsoil_result_frame_count": (c_size_t, [_P]),
    "sphsoil_result_frame_time": (c_int, [_P, c_size_t, POINTER(c_double), POINTER(c_long)]),
    "sphsoil_result_read_field": (c_int, [_P, c_size_t, _S, _DBL, c_size_t]),
    "sphsoil_result_series_count": (c_size_t, [_P]),
    "sphsoil_result_series_name": (_S, [_P, c_size_t]),
    "sphsoil_result_series_length": (c_size_t, [_P]),
    "sphsoil_result_series_units": (_S, [_P, c_size_t]),
    "sphsoil_result_series_description": (_S, [_P, c_size_t]),
    "sphsoil_result_read_series": (c_int, [_P, _S, _DBL, c_size_t]),
    # material point
    "sphsoil_point_create": (c_int, [_S, _PP, ctypes.c_char_p, c_size_t]),
    "sphsoil_point_destroy": (None, [_P]),
    "sphsoil_point_errmsg": (_S, [_P]),
    "sphsoil_point_set_stress": (c_int, [_P, _DBL]),
    "sphsoil_point_get_stress": (c_int, [_P, _DBL]),
    "sphsoil_point_get_strain": (c_int, [_P, _DBL, _DBL, POINTER(c_double)]),
    "sphsoil_point_yield": (c_double, [_P]),
    "sphsoil_point_step": (c_int, [_P, _DBL, c_void_p, _DBL, _DBL]),
}


def _declare(lib, path):
    missing = []
    for name, (restype, argtypes) in _PROTOTYPES.items():
        try:
            fn = getattr(lib, name)
        except AttributeError:
            missing.append(name)
            continue
        fn.restype = restype
        fn.argtypes = argtypes
    if missing:
        raise LibraryNotFound(
            f"{path} lacks {', '.join(missing)}: it is older than this package "
            f"(sphsoil {PACKAGE_VERSION}); rebuild or reinstall libsphsoil"
        )


def _check_versions(lib, path):
    number = lib.sphsoil_version_number()
    major, minor = number // 10000, number // 100 % 100
    text = lib.sphsoil_version_string().decode()
    if major != REQUIRED_MAJOR or minor < REQUIRED_MINOR:
        raise LibraryNotFound(
            f"{path} is libsphsoil {text}; this package (sphsoil {PACKAGE_VERSION}) needs "
            f"{REQUIRED_MAJOR}.x with x >= {REQUIRED_MINOR}"
        )
    schema = lib.sphsoil_schema_version()
    if schema != REQUIRED_SCHEMA:
        raise LibraryNotFound(
            f"{path} (libsphsoil {text}) reads case schema_version {schema}; this package "
            f"was written for schema_version {REQUIRED_SCHEMA}"
        )
    return text, number, schema


lib, library_path = _load()
_declare(lib, library_path)
library_version, library_version_number, schema_version = _check_versions(lib, library_path)


def text(ptr):
    """A const char * result as str ('' for NULL)."""
    return ptr.decode("utf-8", "replace") if ptr else ""


def enc(s):
    return os.fsencode(s) if isinstance(s, os.PathLike) else str(s).encode("utf-8")
