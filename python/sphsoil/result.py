"""Result files (sphsoil_result_*): frames, fields, series, the case as run.

Reads through the library, so no h5py is needed.
"""

import ctypes
import json
import os

import numpy as np

from ._handle import Handle
from ._lib import enc, lib, text
from .errors import SphsoilError, Status, check
from .simulation import _buffer


class Result(Handle):
    """An HDF5 result file written by a Simulation with output (or by
    ``sphsoil run``).  ``Result(path)``; use as a context manager or close()."""

    _what, _destroy = "result", "sphsoil_result_close"

    def __init__(self, path, allow_cut_short=False):
        """A file whose run died before closing it (``cut_short``) raises
        SphsoilError (status ERR_CUT_SHORT, the library's message) unless
        ``allow_cut_short``: then what it holds up to then is read, and
        ``cut_short`` is True."""
        self.path = os.fspath(path)
        err = ctypes.create_string_buffer(1024)
        h = ctypes.c_void_p()
        st = lib.sphsoil_result_open(enc(self.path), ctypes.byref(h), err, len(err))
        self.cut_short = st == Status.ERR_CUT_SHORT
        if st != Status.OK and not (self.cut_short and allow_cut_short and h.value):
            if h.value:
                lib.sphsoil_result_close(h)
            raise SphsoilError(st, err.value.decode("utf-8", "replace"))
        self._h = h.value
        self.particle_count = int(lib.sphsoil_result_particle_count(self._h))
        self.frame_count = int(lib.sphsoil_result_frame_count(self._h))

    def _errmsg(self):
        return text(lib.sphsoil_result_errmsg(self._h)) if self._h else ""

    # -- attributes --------------------------------------------------------
    @property
    def case_json(self):
        """The effective case stored in the file (JSON text)."""
        return text(lib.sphsoil_result_case_json(self._handle()))

    @property
    def case(self):
        """The effective case as a dict."""
        return json.loads(self.case_json)

    @property
    def version(self):
        """The sphsoil version that wrote the file."""
        return text(lib.sphsoil_result_version(self._handle()))

    @property
    def stop_reason(self):
        """"finished", "stopped", "unstable: ...", or "running"."""
        return text(lib.sphsoil_result_stop_reason(self._handle()))

    # -- frames ------------------------------------------------------------------
    def _frame_index(self, frame):
        i = int(frame)
        if i < 0:
            i += self.frame_count
        if not 0 <= i < self.frame_count:
            raise SphsoilError(
                Status.ERR_RANGE, f"{self.path}: frame {frame} out of range ({self.frame_count} frames)"
            )
        return i

    def frame_time(self, frame):
        """(time s, step) of a frame (negative indices count from the end)."""
        t, s = ctypes.c_double(), ctypes.c_long()
        check(lib.sphsoil_result_frame_time(self._handle(), self._frame_index(frame),
                                            ctypes.byref(t), ctypes.byref(s)), self._errmsg)
        return t.value, s.value

    @property
    def frame_times(self):
        """Times of all frames, s."""
        return np.array([self.frame_time(i)[0] for i in range(self.frame_count)])

    def field(self, name, frame=-1, out=None):
        """A frame's field as float64, (N, k) or (N,) for one component, read
        straight into the array (out is reused when given)."""
        k = int(lib.sphsoil_field_components(enc(name)))
        shape = (self.particle_count, k) if k > 1 else (self.particle_count,)
        if k == 0:  # let the library say which fields a frame holds
            shape = (self.particle_count,)
        buf = _buffer(out, shape, name)
        check(lib.sphsoil_result_read_field(self._handle(), self._frame_index(frame), enc(name),
                                            buf.ctypes.data, buf.size), self._errmsg)
        return buf

    # -- series ----------------------------------------------------------------
    @property
    def series_names(self):
        h = self._handle()
        return [text(lib.sphsoil_result_series_name(h, i))
                for i in range(lib.sphsoil_result_series_count(h))]

    @property
    def series_units(self):
        """Units of every series by name, from the datasets' "units"
        attributes ("" in files written before they were recorded)."""
        h = self._handle()
        return {text(lib.sphsoil_result_series_name(h, i)):
                text(lib.sphsoil_result_series_units(h, i))
                for i in range(lib.sphsoil_result_series_count(h))}

    @property
    def series_descriptions(self):
        """One-line description of every series by name."""
        h = self._handle()
        return {text(lib.sphsoil_result_series_name(h, i)):
                text(lib.sphsoil_result_series_description(h, i))
                for i in range(lib.sphsoil_result_series_count(h))}

    def series(self, name, out=None):
        h = self._handle()
        buf = _buffer(out, (int(lib.sphsoil_result_series_length(h)),), name)
        check(lib.sphsoil_result_read_series(h, enc(name), buf.ctypes.data, buf.size),
              self._errmsg)
        return buf

    def series_dict(self):
        return {n: self.series(n) for n in self.series_names}

    def __repr__(self):
        return (f"<sphsoil.Result {self.path!r} {self.particle_count} particles "
                f"{self.frame_count} frames>")
