"""Status codes and the exceptions raised for them."""

import enum

from . import _lib


class Status(enum.IntEnum):
    """sphsoil_status (include/sphsoil.h)."""

    OK = 0
    ERR_NOMEM = 1
    ERR_ARG = 2
    ERR_CASE = 3
    ERR_IO = 4
    ERR_HDF5 = 5
    ERR_UNSTABLE = 6
    STOPPED = 7
    ERR_STATE = 8
    ERR_RANGE = 9
    ERR_NOTFOUND = 10
    ERR_MATERIAL = 11
    ERR_INTERNAL = 12
    ERR_CUT_SHORT = 13

    @classmethod
    def of(cls, code):
        try:
            return cls(code)
        except ValueError:  # a code appended after this package was written
            return code

    def __str__(self):
        return _lib.text(_lib.lib.sphsoil_status_string(int(self)))


class SphsoilError(Exception):
    """A libsphsoil call failed: ``status`` is the Status, ``message`` the
    library's message naming the particle, field or value."""

    def __init__(self, status, message=""):
        self.status = Status.of(status)
        self.message = message or _lib.text(_lib.lib.sphsoil_status_string(int(status)))
        super().__init__(self.message)


class CaseError(SphsoilError, ValueError):
    """The case failed validation.  ``errors`` lists every (path, message)
    pair the library reported, in its order; str() prints them one a line as
    ``sphsoil check`` does ("  path: message", "(case)" for the document)."""

    def __init__(self, errors, source=""):
        self.errors = list(errors)
        self.source = source
        n = len(self.errors)
        head = f"{source}: " if source else ""
        lines = [f"{head}{n} error{'' if n == 1 else 's'}"]
        lines += [f"  {p if p else '(case)'}: {m}" for p, m in self.errors]
        super().__init__(Status.ERR_CASE, "\n".join(lines))

    @property
    def paths(self):
        return [p for p, _ in self.errors]


class UnstableError(SphsoilError):
    """The run blew up (NaN, particles leaving the domain, dt above the
    stable limit); the state at detection is kept (and written as the last
    frame when the simulation has an output file)."""


class NotFoundError(SphsoilError, KeyError):
    """No field, series or frame of that name."""

    def __str__(self):
        return self.message


class MaterialError(SphsoilError):
    """The constitutive update failed."""


_CLASSES = {
    Status.ERR_CASE: SphsoilError,
    Status.ERR_UNSTABLE: UnstableError,
    Status.ERR_NOTFOUND: NotFoundError,
    Status.ERR_MATERIAL: MaterialError,
}


def check(status, message_fn=None):
    """Raise the exception for a failed status; return the Status otherwise
    (OK or STOPPED)."""
    if status == Status.OK or status == Status.STOPPED:
        return Status(status)
    message = message_fn() if message_fn else ""
    raise _CLASSES.get(status, SphsoilError)(status, message)
