"""infilljoint: the incrementally nonlinear relation for infilled rock joints
of Duriez, Darve & Donze (eq. 13 with the moduli of eqs. 22-24), its finite
increment integrator, path drivers, calibration and DEM tools.

Units: the defaults are the paper's MPa and mm (moduli MPa/mm); any
consistent system works (Parameters.scaled / Parameters.si). Signs: sigma > 0
in compression, u > 0 in closure, tau and gamma positive in the shear
direction. The manual's Python reference lists every public name; their
Examples assume ``import infilljoint as ij`` and ``import numpy as np``.
"""
from __future__ import annotations

from pathlib import Path as _Path

from .paths import CND, CNL, CNS, CTD, Mixed, PathResult, drive, read_path, write_path

try:  # the compiled core; without it the pure-Python parts (dem, data, features, paths' CSV) still import
    from ._core import Joint, Parameters, friction_line, increment, moduli, status_message, step_batch
    from ._core import Joint3D, step3d_batch
    from ._core import batch_isa
    from .calibration import calibrate  # SciPy is imported on the first fit, not here
except ImportError as _e:
    _CORE_ERROR = _e

    def __getattr__(name):
        if name in __all__:  # a name of the core (the others are defined without it)
            raise ImportError(f"infilljoint.{name} needs the compiled module infilljoint._core, which did not "
                              f"import ({_CORE_ERROR}); build it with `pip install .`") from _CORE_ERROR
        raise AttributeError(f"module 'infilljoint' has no attribute {name!r}")


def _version() -> str:
    """The installed distribution's version (scikit-build-core reads it from
    CMakeLists.txt's project() line), else the compiled core's."""
    from importlib import metadata

    try:
        return metadata.version("infilljoint")
    except metadata.PackageNotFoundError:
        try:
            from ._core import version
        except ImportError:
            return "unknown"
        return version


__version__ = _version()

__all__ = [
    "Parameters", "Joint", "Joint3D", "moduli", "increment", "friction_line", "step_batch", "step3d_batch",
    "status_message", "batch_isa",
    "CTD", "CND", "CNL", "CNS", "Mixed", "drive", "PathResult", "read_path", "write_path",
    "calibrate", "get_include", "get_library", "get_cmake_dir",
]

_HERE = _Path(__file__).resolve().parent


def get_include() -> str:
    """The folder holding infilljoint.h and the C++ headers.

    Pass it to the compiler (``-I``) of a host that includes
    ``infilljoint.h`` (the C ABI) or ``infilljoint/*.hpp`` (the C++ core);
    the :doc:`/block-code` page shows a build.

    Returns
    -------
    str
        The installed ``include`` folder, or ``cpp/include`` of a source tree.

    Raises
    ------
    FileNotFoundError
        No infilljoint.h next to the package.

    Examples
    --------
    >>> from pathlib import Path
    >>> (Path(ij.get_include()) / "infilljoint.h").is_file()
    True
    """
    for cand in (_HERE / "include", _HERE.parents[1] / "cpp" / "include"):
        if (cand / "infilljoint.h").exists():
            return str(cand)
    raise FileNotFoundError("infilljoint headers not found next to the package")


def get_library() -> str:
    """The path of the shared library with the C ABI (libinfilljoint_c).

    Returns
    -------
    str
        ``lib/libinfilljoint_c.so`` (``.dylib``, ``.dll``) of the
        installed package; the shortest name where several match.

    Raises
    ------
    FileNotFoundError
        The package holds no such library (a build without it).

    Examples
    --------
    >>> "infilljoint_c" in ij.get_library()
    True
    """
    libdir = _HERE / "lib"
    for pattern in ("libinfilljoint_c.so*", "libinfilljoint_c*.dylib", "infilljoint_c.dll"):
        hits = sorted(libdir.glob(pattern), key=lambda p: len(p.name))
        if hits:
            return str(hits[0])
    raise FileNotFoundError(f"libinfilljoint_c not found in {libdir}")


def get_cmake_dir() -> str:
    """The folder for CMake's ``find_package(infilljoint)``.

    Returns
    -------
    str
        The folder of infilljointConfig.cmake: pass it as
        ``-Dinfilljoint_DIR=...``.

    Raises
    ------
    FileNotFoundError
        The package holds no CMake package configuration.

    Examples
    --------
    >>> from pathlib import Path
    >>> (Path(ij.get_cmake_dir()) / "infilljointConfig.cmake").is_file()
    True
    """
    d = _HERE / "lib" / "cmake" / "infilljoint"
    if not d.exists():
        raise FileNotFoundError(f"CMake package config not found in {d}")
    return str(d)
