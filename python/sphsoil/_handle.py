"""The lifetime of a library handle, shared by Case, Simulation, Result and
MaterialPoint: the owned pointer, close() with the matching destroy call,
the context-manager protocol, and close on garbage collection."""

from ._lib import lib


class Handle:
    _what = "handle"  # for the error on use after close
    _destroy = ""  # the library function that frees the handle
    _h = None

    def _handle(self):
        if not self._h:
            raise ValueError(f"the {self._what} is closed")
        return self._h

    def close(self):
        """Free the library's object (idempotent)."""
        h, self._h = self._h, None
        if h:
            getattr(lib, self._destroy)(h)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # at interpreter exit the module's globals may be gone
            pass
