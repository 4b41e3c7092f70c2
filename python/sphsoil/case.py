"""Cases: a JSON document checked by the library (sphsoil_case_*)."""

import ctypes
import json
import numbers
import os

from ._handle import Handle
from ._lib import enc, lib, text
from .errors import CaseError, SphsoilError, Status


class Case(Handle):
    """A case document and its validation state.

    Build one with :meth:`from_file`, :meth:`from_dict`, :meth:`from_json` or
    :meth:`new`; change values by JSON path with :meth:`set`.  Constructors
    raise :class:`CaseError` listing every path and rule the library
    reports, unless ``check=False`` (then the case may be completed with
    :meth:`set` and checked with :meth:`validate`).
    """

    _what, _destroy = "case", "sphsoil_case_destroy"

    def __init__(self, handle, source="", json_text=None, base_dir=None):
        # use the constructors below; handle is an owned sphsoil_case *
        self._h = handle
        self.source = source
        # what the case was built from, so that the same case can be rebuilt
        # in another process (studies): the JSON text, its base directory,
        # then the setter calls in order
        self._json_text = json_text
        self._base_dir = base_dir
        self._sets = []

    # -- constructors ---------------------------------------------------
    @classmethod
    def from_json(cls, json_text, base_dir=None, check=True, source=""):
        """A case from JSON text; base_dir resolves relative file names in it
        (ground-motion records), default the current directory."""
        raw = json_text.encode("utf-8") if isinstance(json_text, str) else bytes(json_text)
        h = ctypes.c_void_p()
        st = lib.sphsoil_case_from_json(
            raw, len(raw), enc(base_dir) if base_dir is not None else None, ctypes.byref(h)
        )
        if not h.value:
            raise SphsoilError(st)
        case = cls(h.value, source, raw.decode("utf-8", "replace"), base_dir)
        if check:
            case._raise_if_invalid()
        return case

    @classmethod
    def from_dict(cls, document, base_dir=None, check=True):
        """A case from a dict (as json.load gives)."""
        return cls.from_json(json.dumps(document), base_dir, check, source="<dict>")

    @classmethod
    def from_file(cls, path, check=True):
        """A case from a JSON file; relative names in it resolve against its
        directory."""
        path = os.fspath(path)
        h = ctypes.c_void_p()
        st = lib.sphsoil_case_from_file(enc(path), ctypes.byref(h))
        if not h.value:
            raise SphsoilError(st)
        if st == Status.ERR_IO:
            msg = text(lib.sphsoil_case_errmsg(h.value))
            lib.sphsoil_case_destroy(h.value)
            raise SphsoilError(st, msg.strip() or f"{path}: cannot read")
        with open(path, "rb") as f:
            raw = f.read().decode("utf-8", "replace")
        case = cls(h.value, path, raw, os.path.dirname(os.path.abspath(path)))
        if check:
            case._raise_if_invalid()
        return case

    @classmethod
    def new(cls):
        """An empty document to fill in with :meth:`set`."""
        h = ctypes.c_void_p()
        st = lib.sphsoil_case_new(ctypes.byref(h))
        if not h.value:
            raise SphsoilError(st)
        return cls(h.value, "<new>", None, None)

    # -- changing and checking -----------------------------------------
    def set(self, path, value):
        """Set a value by JSON path ("materials[0].friction_angle"): a number,
        str, bool or a flat sequence of numbers.  Invalidates the case until
        :meth:`validate`.  Returns self."""
        h, p = self._handle(), enc(path)
        if isinstance(value, bool):
            st = lib.sphsoil_case_set_bool(h, p, int(value))
        elif isinstance(value, numbers.Real):
            st = lib.sphsoil_case_set_number(h, p, float(value))
        elif isinstance(value, str):
            st = lib.sphsoil_case_set_string(h, p, value.encode("utf-8"))
        else:
            try:
                if isinstance(value, (dict, bytes)):
                    raise TypeError
                vals = [float(v) for v in value]
            except (TypeError, ValueError):
                raise TypeError(
                    f"{path}: a case value is a number, str, bool or a flat sequence of "
                    f"numbers, not {type(value).__name__}"
                ) from None
            arr = (ctypes.c_double * len(vals))(*vals)
            st = lib.sphsoil_case_set_array(h, p, arr, len(vals))
        if st != Status.OK:
            raise SphsoilError(st, f"{path}: {Status.of(st)} (malformed path or index)")
        self._sets.append((str(path), value))
        return self

    def validate(self):
        """Validate; raise CaseError with every error, or return self."""
        lib.sphsoil_case_validate(self._handle())
        self._raise_if_invalid()
        return self

    def _raise_if_invalid(self):
        if not self.is_valid:
            raise CaseError(self.errors, self.source)

    @property
    def is_valid(self):
        return bool(lib.sphsoil_case_is_valid(self._handle()))

    @property
    def errors(self):
        """[(path, message), ...] from the last parse or validation."""
        h = self._handle()
        out = []
        for i in range(lib.sphsoil_case_error_count(h)):
            p, m = ctypes.c_char_p(), ctypes.c_char_p()
            lib.sphsoil_case_error(h, i, ctypes.byref(p), ctypes.byref(m))
            out.append((text(p.value), text(m.value)))
        return out

    # -- what the library says about it ---------------------------------
    @property
    def effective_json(self):
        """The case as it will run, every default filled in (JSON text)."""
        return text(lib.sphsoil_case_effective_json(self._handle()))

    def to_dict(self):
        """The effective case as a dict."""
        return json.loads(self.effective_json)

    @property
    def summary(self):
        """What would run, as printed by `sphsoil check`."""
        return text(lib.sphsoil_case_summary(self._handle()))

    @property
    def name(self):
        return text(lib.sphsoil_case_name(self._handle()))

    @property
    def particle_count(self):
        return int(lib.sphsoil_case_particle_count(self._handle()))

    @property
    def estimated_steps(self):
        return float(lib.sphsoil_case_estimated_steps(self._handle()))

    @property
    def end_time(self):
        return float(lib.sphsoil_case_end_time(self._handle()))

    @staticmethod
    def reference_markdown():
        """The case reference (every parameter, default, range, units)."""
        return text(lib.sphsoil_case_reference_markdown())

    def recipe(self):
        """(json_text, base_dir, [(path, value), ...]): what rebuilds this case
        in another process, in the same order of calls."""
        if self._json_text is None:
            raise ValueError("a case built with Case.new() has no JSON text to send")
        return self._json_text, self._base_dir, list(self._sets)

    @classmethod
    def from_recipe(cls, json_text, base_dir, sets):
        case = cls.from_json(json_text, base_dir, check=False, source="<study member>")
        for path, value in sets:
            case.set(path, value)
        return case.validate()

    def __repr__(self):
        state = "closed" if not self._h else ("valid" if self.is_valid else "invalid")
        return f"<sphsoil.Case {self.name or self.source!r} {state}>"
