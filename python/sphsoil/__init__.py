"""sphsoil: Python access to libsphsoil, the 2D plane-strain SPH solver for
soil with Mohr-Coulomb elasto-plasticity (Ono, Nishida & Kiyono 2006).

    import sphsoil
    case = sphsoil.Case.from_file("cases/compression_case1.json")
    sim = sphsoil.Simulation(case, threads=2)
    sim.run()
    stress = sim.series("axial_stress")     # numpy array
    sigma = sim.field("stress")             # (N, 4): xx yy zz xy, Pa

Everything runs in the C library (found as described in sphsoil._lib);
parameter studies are in sphsoil.study.
"""

from ._lib import (
    ENV_VAR,
    PACKAGE_VERSION as __version__,
    LibraryNotFound,
    library_path,
    library_version,
    library_version_number,
    schema_version,
)
from .case import Case
from .errors import (
    CaseError,
    MaterialError,
    NotFoundError,
    SphsoilError,
    Status,
    UnstableError,
)
from .fields import FieldInfo, fields
from .point import MaterialPoint
from .result import Result
from .simulation import ProgressInfo, Simulation, Stage

__all__ = [
    "Case",
    "CaseError",
    "ENV_VAR",
    "FieldInfo",
    "LibraryNotFound",
    "MaterialError",
    "MaterialPoint",
    "NotFoundError",
    "ProgressInfo",
    "Result",
    "Simulation",
    "SphsoilError",
    "Stage",
    "Status",
    "UnstableError",
    "fields",
    "library_path",
    "library_version",
    "library_version_number",
    "schema_version",
]
