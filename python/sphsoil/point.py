"""The single material-point driver (sphsoil_point_*): the constitutive law
without particles, for element tests and calibration."""

import ctypes
import json

import numpy as np

from ._handle import Handle
from ._lib import lib, text
from .errors import SphsoilError, Status, check


def _vec4(values, what):
    a = np.ascontiguousarray(values, dtype=np.float64)
    if a.shape != (4,):
        raise ValueError(f"{what}: four components (xx, yy, zz, xy) needed, got shape {a.shape}")
    return a


class MaterialPoint(Handle):
    """A material point of one material, given in case syntax as a dict or
    JSON text, e.g. ``{"model": "mohr_coulomb", "young": 1e7, "poisson": 0.3,
    "density": 1800, "cohesion": 1e4, "friction_angle": 30,
    "dilatancy_angle": 15}``.  Tensors are (xx, yy, zz, xy), tension
    positive; strains are tensor components.  The stress starts at zero."""

    _what, _destroy = "material point", "sphsoil_point_destroy"

    def __init__(self, material):
        raw = material if isinstance(material, str) else json.dumps(material)
        err = ctypes.create_string_buffer(1024)
        h = ctypes.c_void_p()
        st = lib.sphsoil_point_create(raw.encode("utf-8"), ctypes.byref(h), err, len(err))
        if st != Status.OK:
            raise SphsoilError(st, err.value.decode("utf-8", "replace"))
        self._h = h.value

    def _errmsg(self):
        return text(lib.sphsoil_point_errmsg(self._h)) if self._h else ""

    @property
    def stress(self):
        s = np.empty(4)
        check(lib.sphsoil_point_get_stress(self._handle(), s.ctypes.data), self._errmsg)
        return s

    @stress.setter
    def stress(self, sigma):
        s = _vec4(sigma, "stress")
        check(lib.sphsoil_point_set_stress(self._handle(), s.ctypes.data), self._errmsg)

    def strain(self):
        """(accumulated strain, plastic strain tensor, kappa)."""
        e, ep, k = np.empty(4), np.empty(4), ctypes.c_double()
        check(lib.sphsoil_point_get_strain(self._handle(), e.ctypes.data, ep.ctypes.data,
                                           ctypes.byref(k)), self._errmsg)
        return e, ep, k.value

    @property
    def yield_value(self):
        """The yield function f at the current stress, Pa (0 when elastic)."""
        return float(lib.sphsoil_point_yield(self._handle()))

    def step(self, deps, stress_controlled=None, target=None):
        """One increment with mixed control: component k takes the strain
        increment deps[k] where stress_controlled[k] is false, else its stress
        is driven to target[k].  Returns the new stress."""
        d = _vec4(deps, "deps")
        out = np.empty(4)
        ctrl = None
        tgt = np.zeros(4)
        if stress_controlled is not None:
            flags = [1 if c else 0 for c in stress_controlled]
            if len(flags) != 4:
                raise ValueError("stress_controlled: four flags needed")
            ctrl = (ctypes.c_int * 4)(*flags)
            if target is not None:
                tgt = _vec4(target, "target")
        st = lib.sphsoil_point_step(self._handle(), d.ctypes.data,
                                    ctypes.cast(ctrl, ctypes.c_void_p) if ctrl else None,
                                    tgt.ctypes.data, out.ctypes.data)
        check(st, self._errmsg)
        return out

