"""Simulations (sphsoil_sim_*): advance, run, progress, stop, fields, series."""

import collections
import ctypes
import math
import os
import signal
import threading
import weakref

import numpy as np

from ._handle import Handle
from ._lib import PROGRESS_FN, Progress, enc, lib, text
from .case import Case
from .errors import NotFoundError, SphsoilError, Status, check

#: A snapshot of sphsoil_progress.
ProgressInfo = collections.namedtuple(
    "ProgressInfo",
    "time end_time fraction dt step stage nstages kinetic_energy wall_seconds",
)

Stage = collections.namedtuple("Stage", "t_start t_end end_reason")


def _progress_info(p):
    return ProgressInfo(
        p.time, p.end_time, p.fraction, p.dt, p.step, p.stage, p.nstages,
        p.kinetic_energy, p.wall_seconds,
    )


def as_case(case):
    """A Case from a Case, a dict, or a path to a JSON file."""
    if isinstance(case, Case):
        return case
    if isinstance(case, dict):
        return Case.from_dict(case)
    if isinstance(case, (str, os.PathLike)):
        return Case.from_file(case)
    raise TypeError(f"a case is a sphsoil.Case, a dict or a path, not {type(case).__name__}")


def _buffer(out, shape, what):
    """out, checked to be a writeable C-contiguous float64 array of shape, or
    a new one: the library writes straight into it."""
    if out is None:
        return np.empty(shape, dtype=np.float64)
    if (
        not isinstance(out, np.ndarray)
        or out.dtype != np.float64
        or not out.flags.c_contiguous
        or not out.flags.writeable
        or out.shape != shape
    ):
        raise ValueError(f"{what}: out must be a writeable C-contiguous float64 array of shape {shape}")
    return out


class Simulation(Handle):
    """A running simulation of a case.

    ``Simulation(case, threads=2, output="out.h5")``: case is a Case, a dict
    or a path; the library copies it.  ``threads``: at most that many OpenMP
    threads (the run times 1 thread against them now and then and runs the
    faster); 0, the default, one per 500 particles up to the cores.  ``output`` opens an HDF5 result file
    (frames at the case's output interval, the series, the effective case)
    before the first step.  ``progress`` is a callable given a ProgressInfo
    at most every ``progress_interval`` wall seconds during advance; a true
    return value stops the run (advance then returns Status.STOPPED).
    """

    _what, _destroy = "simulation", "sphsoil_sim_destroy"

    def __init__(self, case, threads=0, output=None, progress=None, progress_interval=1.0):
        case = as_case(case)
        if not case.is_valid:
            case.validate()
        err = ctypes.create_string_buffer(1024)
        h = ctypes.c_void_p()
        st = lib.sphsoil_sim_create(case._handle(), ctypes.byref(h), err, len(err))
        if st != Status.OK:
            raise SphsoilError(st, err.value.decode("utf-8", "replace"))
        self._h = h.value
        self._lock = threading.Lock()  # guards the handle's lifetime against request_stop
        self._progress = progress
        self._progress_interval = float(progress_interval)
        self._callback_error = None
        # The ctypes trampoline must outlive every call that may invoke it, so
        # the simulation holds it; it reaches the simulation through a weak
        # reference, so that no cycle keeps a dropped simulation (and its
        # particles) alive until the cyclic collector runs.
        me = weakref.ref(self)

        def trampoline(p, _user):
            sim = me()
            return sim._on_progress(p) if sim is not None else 0

        self._trampoline = PROGRESS_FN(trampoline)
        self.case_name = case.name
        self.output = None
        self._particles = int(lib.sphsoil_sim_particle_count(self._h))
        self.threads = 0
        self.set_threads(threads)
        if output is not None:
            self.open_output(output)

    # -- configuration ---------------------------------------------------
    def _errmsg(self):
        return text(lib.sphsoil_sim_errmsg(self._h)) if self._h else ""

    def set_threads(self, n):
        check(lib.sphsoil_sim_set_threads(self._handle(), int(n)), self._errmsg)
        self.threads = int(n)

    def open_output(self, path):
        """Write results to path (HDF5, plus the XDMF sidecar) while running."""
        path = os.fspath(path)
        check(lib.sphsoil_sim_open_output(self._handle(), enc(path)), self._errmsg)
        self.output = path

    def close_output(self):
        """Write the final frame and the stop reason and close the file."""
        check(lib.sphsoil_sim_close_output(self._handle()), self._errmsg)

    # -- running ---------------------------------------------------------------
    def _on_progress(self, p):
        # Called by the library from inside advance, on the advancing thread.
        # An exception here (KeyboardInterrupt included) stops the run and is
        # raised again when advance returns.
        try:
            if self._progress is not None:
                return 1 if self._progress(_progress_info(p.contents)) else 0
            return 0
        except BaseException as e:  # noqa: B902 -- re-raised after advance
            self._callback_error = e
            return 1

    def advance(self, t=None, max_steps=0):
        """Advance until simulated time t (s; None: the end of the case),
        max_steps steps (0: no limit), the end of the case or a stop request.
        Returns Status.OK or Status.STOPPED; raises UnstableError when the run
        blew up (the state at detection is kept)."""
        h = self._handle()
        # Ctrl-C: Python runs its signal handlers only between bytecodes, so
        # during advance the SIGINT handler (the default one, in the main
        # thread) is replaced by one that requests a stop, and the trampoline
        # is installed also without a user callback so that handlers get to
        # run at least every 0.2 s.  KeyboardInterrupt is raised once advance
        # has returned after the current step.
        interval = self._progress_interval if self._progress is not None else 0.2
        check(lib.sphsoil_sim_set_progress_callback(h, self._trampoline, None, interval))
        self._callback_error = None
        target = math.inf if t is None else float(t)
        interrupted = []
        previous = None
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):

            def on_sigint(signum, frame):
                interrupted.append(signum)
                lib.sphsoil_sim_request_stop(h)

            previous = signal.signal(signal.SIGINT, on_sigint)
        try:
            st = lib.sphsoil_sim_advance(h, target, int(max_steps))
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
            lib.sphsoil_sim_set_progress_callback(h, PROGRESS_FN(), None, 0.0)
        if self._callback_error is not None:
            e, self._callback_error = self._callback_error, None
            raise e
        if interrupted:
            raise KeyboardInterrupt
        return check(st, self._errmsg)

    def run(self):
        """Advance to the end of the case (see advance)."""
        return self.advance(None, 0)

    def request_stop(self):
        """Ask a running advance to return Status.STOPPED after the current
        step.  Safe from any thread."""
        with self._lock:
            if self._h:
                lib.sphsoil_sim_request_stop(self._h)

    def set_progress(self, fn, interval=1.0):
        """Set (or with None remove) the progress callable."""
        self._progress = fn
        self._progress_interval = float(interval)

    # -- state -------------------------------------------------------------------
    @property
    def finished(self):
        return bool(lib.sphsoil_sim_finished(self._handle()))

    @property
    def time(self):
        return float(lib.sphsoil_sim_time(self._handle()))

    @property
    def step(self):
        return int(lib.sphsoil_sim_step(self._handle()))

    @property
    def dt(self):
        return float(lib.sphsoil_sim_dt(self._handle()))

    @property
    def particle_count(self):
        return self._particles

    @property
    def stop_reason(self):
        return text(lib.sphsoil_sim_stop_reason(self._handle()))

    def progress(self):
        """A ProgressInfo snapshot (safe from another thread during advance)."""
        p = Progress()
        check(lib.sphsoil_sim_progress(self._handle(), ctypes.byref(p)))
        return _progress_info(p)

    @property
    def stages(self):
        """[Stage(t_start, t_end, end_reason), ...]; NaN times while not reached."""
        h = self._handle()
        out = []
        for i in range(lib.sphsoil_sim_stage_count(h)):
            t0, t1, why = ctypes.c_double(), ctypes.c_double(), ctypes.c_char_p()
            check(lib.sphsoil_sim_stage_info(h, i, ctypes.byref(t0), ctypes.byref(t1),
                                             ctypes.byref(why)))
            out.append(Stage(t0.value, t1.value, text(why.value)))
        return out

    # -- fields --------------------------------------------------------------
    @staticmethod
    def field_components(name):
        """Components of a particle field (0 for an unknown name)."""
        return int(lib.sphsoil_field_components(enc(name)))

    def field(self, name, out=None):
        """A particle field in case order as a float64 array: (N, k) for a
        field of k > 1 components, (N,) for one component.  The library writes
        straight into the array (out, when given, is reused: no allocation)."""
        k = self.field_components(name)
        if k == 0:
            raise NotFoundError(Status.ERR_NOTFOUND, f"no particle field {name!r}")
        shape = (self._particles, k) if k > 1 else (self._particles,)
        buf = _buffer(out, shape, name)
        check(lib.sphsoil_sim_get_field(self._handle(), enc(name), buf.ctypes.data, buf.size),
              self._errmsg)
        return buf

    def set_field(self, name, values):
        """Overwrite a settable field ("velocity", "stress", "plastic_strain")
        from values in case order."""
        k = self.field_components(name)
        if k == 0:
            raise NotFoundError(Status.ERR_NOTFOUND, f"no particle field {name!r}")
        arr = np.ascontiguousarray(values, dtype=np.float64)
        if arr.size != self._particles * k:
            raise ValueError(f"{name}: {self._particles} x {k} values needed, got {arr.size}")
        check(lib.sphsoil_sim_set_field(self._handle(), enc(name), arr.ctypes.data, arr.size),
              self._errmsg)

    # -- series ----------------------------------------------------------------
    @property
    def series_names(self):
        h = self._handle()
        return [text(lib.sphsoil_sim_series_name(h, i)) for i in range(lib.sphsoil_sim_series_count(h))]

    @property
    def series_units(self):
        """Units of every series by name ("s", "J/m", "m", "N/m", "Pa", "1", ...)."""
        h = self._handle()
        return {text(lib.sphsoil_sim_series_name(h, i)): text(lib.sphsoil_sim_series_units(h, i))
                for i in range(lib.sphsoil_sim_series_count(h))}

    @property
    def series_descriptions(self):
        """One-line description of every series by name."""
        h = self._handle()
        return {text(lib.sphsoil_sim_series_name(h, i)):
                text(lib.sphsoil_sim_series_description(h, i))
                for i in range(lib.sphsoil_sim_series_count(h))}

    def series(self, name, out=None):
        """A recorded series (one value per recorded step) as a float64 array."""
        h = self._handle()
        n = int(lib.sphsoil_sim_series_length(h))
        buf = _buffer(out, (n,), name)
        st = lib.sphsoil_sim_get_series(h, enc(name), buf.ctypes.data, buf.size)
        if st == Status.ERR_NOTFOUND:
            raise NotFoundError(st, f"no series {name!r} (series: {' '.join(self.series_names)})")
        check(st, self._errmsg)
        return buf

    def series_dict(self):
        """Every series by name."""
        return {n: self.series(n) for n in self.series_names}

    def series_last(self, name):
        v = ctypes.c_double()
        st = lib.sphsoil_sim_series_last(self._handle(), enc(name), ctypes.byref(v))
        if st == Status.ERR_NOTFOUND:
            raise NotFoundError(st, f"no series {name!r}")
        check(st, self._errmsg)
        return v.value

    # -- lifetime ----------------------------------------------------------------
    def close(self):
        """Close the output (as close_output) and free the simulation."""
        lock = getattr(self, "_lock", None)
        if lock is None:  # the constructor failed before the handle existed
            return
        with lock:  # not while request_stop uses the handle
            super().close()

    def __repr__(self):
        if not self._h:
            return "<sphsoil.Simulation closed>"
        return (f"<sphsoil.Simulation {self.case_name!r} {self._particles} particles "
                f"t={self.time:.6g} s step {self.step}>")
