"""The library's table of particle fields: names, components, units and
meaning, as sphsoil_field_* give them (the same table drives the result
file's frames, the XDMF sidecar and Simulation.field)."""

import collections

from ._lib import enc, lib, text

FieldInfo = collections.namedtuple(
    "FieldInfo", "name components units description stored settable")


def fields():
    """Every particle field the library knows, in its table's order (the
    fields a result frame stores come first)."""
    out = []
    for i in range(lib.sphsoil_field_count()):
        name = text(lib.sphsoil_field_name(i))
        b = enc(name)
        out.append(FieldInfo(name, int(lib.sphsoil_field_components(b)),
                             text(lib.sphsoil_field_units(b)),
                             text(lib.sphsoil_field_description(b)),
                             bool(lib.sphsoil_field_stored(b)),
                             bool(lib.sphsoil_field_settable(b))))
    return out
