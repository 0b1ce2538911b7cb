"""Loading paths (legs), the path driver and the CSV layout of path files.

Targets are totals: a target below the current value runs the leg
backwards (an unloading). The manual's :doc:`/guides/paths` page shows
paths of every kind.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .outputs import atomic_output

if TYPE_CHECKING:
    from . import _core

HEADER = ("gamma_mm", "u_mm", "tau_MPa", "sigma_MPa")
#: an ensemble's columns beside the means (`dem ensemble`): the seeds' sample standard deviation
STD_SUFFIX = "_std"
#: rows per leg a drive may ask for: 1e5 rows are 3.2 MB per leg in memory and
#: about 5 MB of CSV; more is a typo (1e8 rows took 4.8 GB and minutes, then failed)
MAX_POINTS = 100_000


def _finite(name: str, v: float) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


@dataclass(frozen=True)
class CTD:
    """Constant tangential displacement (oedometric): dgamma = 0.

    Parameters
    ----------
    u : float, optional
        Total normal displacement to reach [length], > 0 closing.
    sigma : float, optional
        Normal stress to reach [stress], >= 0. Give exactly one of u, sigma.

    Raises
    ------
    ValueError
        Neither or both targets, a non-finite one, or sigma < 0.

    Examples
    --------
    >>> r = ij.drive(ij.Parameters(), ij.CTD(sigma=5.0), points=10)
    >>> print(f"sigma {r.sigma[-1]:.4f} u {r.u[-1]:.4f}")
    sigma 5.0000 u 0.2193
    >>> ij.CTD(u=0.1, sigma=5.0)
    Traceback (most recent call last):
        ...
    ValueError: CTD needs exactly one target: u=... or sigma=...
    """

    u: float | None = None
    sigma: float | None = None

    def __post_init__(self):
        if (self.u is None) == (self.sigma is None):
            raise ValueError("CTD needs exactly one target: u=... or sigma=...")
        if self.sigma is not None and _finite("CTD sigma", self.sigma) < 0:
            raise ValueError(f"CTD sigma target must be >= 0, got {self.sigma}")

    def _leg(self):
        from ._core import Leg

        if self.u is not None:
            return Leg.ctd_u(_finite("CTD u", self.u))
        return Leg.ctd_sigma(_finite("CTD sigma", self.sigma))


@dataclass(frozen=True)
class CND:
    """Constant normal displacement (constant volume): du = 0.

    Parameters
    ----------
    gamma : float
        Total shear displacement to reach [length].

    Examples
    --------
    Table 2's constant-volume shear from 0 to 1 mm at 5 MPa:

    >>> r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.CND(gamma=1.0)], points=10)
    >>> print(f"tau {r.tau[-1]:.4f} sigma {r.sigma[-1]:.4f}")
    tau 2.3803 sigma 6.6897
    """

    gamma: float

    def _leg(self):
        from ._core import Leg

        return Leg.cnd(_finite("CND gamma", self.gamma))


@dataclass(frozen=True)
class CNS:
    """Constant normal stiffness: sigma = sigma_start - K (u - u_start).

    Parameters
    ----------
    gamma : float
        Total shear displacement to reach [length].
    stiffness : float
        Normal stiffness K of the surroundings [stress/length], >= 0
        (0 is CNL).

    Raises
    ------
    ValueError
        A non-finite or negative stiffness.

    Examples
    --------
    >>> r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.CNS(gamma=1.0, stiffness=20.0)], points=10)
    >>> print(f"tau {r.tau[-1]:.4f} sigma {r.sigma[-1]:.4f} u {r.u[-1]:.4f}")
    tau 2.1507 sigma 5.4211 u 0.1982
    """

    gamma: float
    stiffness: float

    def __post_init__(self):
        if _finite("CNS stiffness", self.stiffness) < 0:
            raise ValueError(f"CNS stiffness must be >= 0, got {self.stiffness}")

    def _leg(self):
        from ._core import Leg

        return Leg.cns(_finite("CNS gamma", self.gamma), float(self.stiffness))


@dataclass(frozen=True)
class CNL:
    """Constant normal load: sigma held at its value at the leg's start.

    Parameters
    ----------
    gamma : float
        Total shear displacement to reach [length].

    Examples
    --------
    >>> r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.CNL(gamma=1.0)], points=10)
    >>> print(f"tau {r.tau[-1]:.4f} sigma {r.sigma[-1]:.4f} u {r.u[-1]:.4f}")
    tau 2.0628 sigma 5.0000 u 0.1909
    """

    gamma: float

    def _leg(self):
        from ._core import Leg

        return Leg.cnl(_finite("CNL gamma", self.gamma))


@dataclass(frozen=True)
class Mixed:
    """General mixed control: a dtau + b dsigma + c dgamma + e du = 0.

    Parameters
    ----------
    gamma : float
        Total shear displacement to reach [length].
    a, b : float, optional
        Coefficients of dtau and dsigma [-], default 0.
    c, e : float, optional
        Coefficients of dgamma and du [stress/length], default 0.

    Examples
    --------
    b = 1 alone holds sigma: the CNL shear.

    >>> r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.Mixed(gamma=1.0, b=1.0)], points=10)
    >>> print(f"tau {r.tau[-1]:.4f} sigma {r.sigma[-1]:.4f}")
    tau 2.0628 sigma 5.0000
    """

    gamma: float
    a: float = 0.0
    b: float = 0.0
    c: float = 0.0
    e: float = 0.0

    def _leg(self):
        from ._core import Leg

        return Leg.condition(_finite("Mixed gamma", self.gamma), *(_finite(k, getattr(self, k)) for k in "abce"))


@dataclass
class PathResult:
    """Rows of a driven path: row 0 is the start state, then `points` per leg.

    Attributes
    ----------
    gamma, u : numpy.ndarray
        Shear and normal displacement per row [length].
    tau, sigma : numpy.ndarray
        Shear and normal stress per row [stress].
    final : Joint
        The joint at the end of the path (a start for the next drive).
    stats : dict
        The integrator's work (substeps, rejected, events, evaluations).

    Examples
    --------
    >>> r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.CND(gamma=1.0)], points=10)
    >>> print(len(r), f"{r.final.tau:.4f}")
    21 2.3803
    """

    gamma: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    final: "_core.Joint"
    stats: dict

    def __len__(self):
        return len(self.gamma)

    def leg(self, i: int, points: int) -> "PathResult":
        """Rows of leg i (its start row included).

        Parameters
        ----------
        i : int
            Leg index, from 0.
        points : int
            The rows per leg the path was driven with.

        Returns
        -------
        PathResult
            ``points + 1`` rows (fewer past the end); final and stats those
            of the whole path.

        Examples
        --------
        >>> r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.CND(gamma=1.0)], points=10)
        >>> shear = r.leg(1, 10)
        >>> print(len(shear), f"{shear.gamma[0]:.1f} {shear.gamma[-1]:.1f} {shear.sigma[0]:.4f}")
        11 0.0 1.0 5.0000
        """
        sl = slice(i * points, (i + 1) * points + 1)
        return PathResult(self.gamma[sl], self.u[sl], self.tau[sl], self.sigma[sl], self.final, self.stats)

    def to_csv(self, path) -> None:
        """Writes the rows as a path file (`write_path`).

        Parameters
        ----------
        path : str or path-like
            The CSV file to write (replaced if it exists).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> f = pathlib.Path(tempfile.mkdtemp()) / "ctd.csv"
        >>> ij.drive(ij.Parameters(), ij.CTD(sigma=5.0), points=4).to_csv(f)
        >>> d = ij.read_path(f)
        >>> print(len(d["sigma"]), f"{d['u'][-1]:.4f} {d['sigma'][-1]:.4f}")
        5 0.2193 5.0000
        """
        write_path(path, self.gamma, self.u, self.tau, self.sigma)


def drive(p: "_core.Parameters", legs: Sequence, start=None, tol: float = 1e-8, points: int = 200) -> PathResult:
    """Runs the legs in sequence and returns the path.

    Parameters
    ----------
    p : Parameters
        The relation's parameters.
    legs : leg or sequence of legs
        `CTD`, `CND`, `CNL`, `CNS` or `Mixed`, run in order. Targets are
        totals: a target below the current value runs the leg backwards.
    start : Joint, optional
        The start state (its parameters are not used); default the virgin
        state (all zero).
    tol : float, optional
        Relative tolerance of the integration, default 1e-8.
    points : int, optional
        Rows per leg, in [1, 100000], default 200.

    Returns
    -------
    PathResult
        The start state as row 0, then `points` rows per leg.

    Raises
    ------
    ValueError
        points out of range, a non-finite tol or target, or a leg the
        relation cannot follow (e.g. a sigma target it cannot reach).
    RuntimeError
        The integrator cannot meet tol within its substep budget.

    Examples
    --------
    >>> p = ij.Parameters()
    >>> r = ij.drive(p, [ij.CTD(sigma=5.0), ij.CND(gamma=1.0)], points=10)
    >>> print(f"{r.gamma[-1]:.4f} {r.tau[-1]:.4f} {r.sigma[-1]:.4f}")
    1.0000 2.3803 6.6897
    >>> back = ij.drive(p, ij.CND(gamma=0.0), start=r.final, points=10)  # the shear reversed
    >>> print(f"{back.gamma[-1]:.4f} {back.tau[-1]:.4f}")
    0.0000 -0.6662
    """
    if isinstance(legs, (CTD, CND, CNL, CNS, Mixed)):
        legs = [legs]
    if isinstance(points, bool) or int(points) != points or not 1 <= points <= MAX_POINTS:
        raise ValueError(f"points (rows per leg) must be an integer in [1, {MAX_POINTS}], got {points}")
    from . import _core

    tol = _finite("tol", tol)
    g, u, t, sg, final, stats = _core.drive(p, [leg._leg() for leg in legs], start or _core.Joint(p), tol,
                                            int(points))
    return PathResult(g, u, t, sg, final, stats)


def write_path(path, gamma, u, tau, sigma) -> None:
    """Writes a path file: CSV with the header gamma_mm,u_mm,tau_MPa,sigma_MPa.

    Written atomically (a temporary file renamed over the target), its
    folder created if missing; values with 10 significant digits.

    Parameters
    ----------
    path : str or path-like
        The CSV file (replaced if it exists).
    gamma, u : sequence of float
        Shear and normal displacement per row [mm].
    tau, sigma : sequence of float
        Shear and normal stress per row [MPa].

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "leg.csv"
    >>> ij.write_path(f, [0.0, 0.5], [0.0, 0.01], [0.0, 1.2], [5.0, 5.0])
    >>> print(f.read_text().splitlines()[0])
    gamma_mm,u_mm,tau_MPa,sigma_MPa
    """
    with atomic_output(path) as tmp, tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        for row in zip(gamma, u, tau, sigma):
            w.writerow([f"{v:.10g}" for v in row])


def read_path(path) -> dict:
    """Reads a path file (CSV with the header gamma_mm,u_mm,tau_MPa,sigma_MPa).

    Parameters
    ----------
    path : str or path-like
        The CSV file; other columns are ignored, UTF-8 (a byte-order mark
        is allowed).

    Returns
    -------
    dict of str to numpy.ndarray
        The columns keyed gamma, u [mm], tau, sigma [MPa].

    Raises
    ------
    ValueError
        Naming the file and the problem: not UTF-8, a missing column, a
        non-numeric or non-finite value (with its line), fewer than 2 rows.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "leg.csv"
    >>> ij.write_path(f, [0.0, 0.5], [0.0, 0.01], [0.0, 1.2], [5.0, 5.0])
    >>> d = ij.read_path(f)
    >>> print(sorted(d), f"{d['tau'][-1]:.4f}")
    ['gamma', 'sigma', 'tau', 'u'] 1.2000
    >>> _ = f.write_text("gamma_mm,u_mm,tau_MPa\\n0,0,0\\n")
    >>> ij.read_path(f)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    ValueError: ...leg.csv: missing column(s) sigma_MPa; expected header gamma_mm,u_mm,tau_MPa,sigma_MPa
    """
    path = Path(path)
    try:  # utf-8-sig: a byte-order mark (spreadsheet export) is not part of the first header
        with path.open(newline="", encoding="utf-8-sig") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not UTF-8 text (byte {e.start}); save the CSV as UTF-8") from None
    if not rows:
        raise ValueError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    missing = [h for h in HEADER if h not in header]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; expected header {','.join(HEADER)}")
    idx = [header.index(h) for h in HEADER]
    data = []
    for n, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            vals = [float(row[i]) for i in idx]
        except (ValueError, IndexError):
            raise ValueError(f"{path}: line {n}: non-numeric or missing value in {row}") from None
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"{path}: line {n}: non-finite value in {row}")
        data.append(vals)
    if len(data) < 2:
        raise ValueError(f"{path}: need at least 2 data rows, got {len(data)}")
    a = np.array(data)
    return {"gamma": a[:, 0], "u": a[:, 1], "tau": a[:, 2], "sigma": a[:, 3]}


def read_std(path) -> dict | None:
    """The seed spread columns of a path file: ``gamma_mm_std, u_mm_std,
    tau_MPa_std, sigma_MPa_std`` (an ensemble's sample standard deviation of
    the seeds beside each mean column), or None for a file without them.

    Parameters
    ----------
    path : str or Path
        A path file in the contract layout (read_path reads its means).

    Returns
    -------
    dict or None
        numpy arrays keyed gamma, u, tau, sigma (the units of their columns),
        one value per data row.

    Raises
    ------
    ValueError
        Some of the four columns only, or a value that is not a finite
        number >= 0, naming the file, the column and the line.

    Examples
    --------
    >>> read_std("ens/cnl_sigma05.csv")["tau"][:3]   # doctest: +SKIP
    array([0.    , 0.0121, 0.0154])
    """
    path = Path(path)
    with path.open(newline="", encoding="utf-8-sig") as f:
        rows = [r for r in csv.reader(f) if r]
    header = [h.strip() for h in rows[0]] if rows else []
    names = [h + STD_SUFFIX for h in HEADER]
    have = [n for n in names if n in header]
    if not have:
        return None
    if len(have) < len(names):
        raise ValueError(f"{path}: {', '.join(have)}: a seed spread needs all four columns "
                         f"{','.join(names)}; missing {', '.join(n for n in names if n not in have)}")
    idx = [header.index(n) for n in names]
    out = np.empty((len(rows) - 1, len(names)))
    for line, row in enumerate(rows[1:], start=2):
        for j, i in enumerate(idx):
            try:
                v = float(row[i])
            except (ValueError, IndexError):
                v = float("nan")
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{path}: line {line}: {names[j]}: must be a finite standard deviation >= 0, "
                                 f"got {row[i] if i < len(row) else 'nothing'!r}")
            out[line - 2, j] = v
    return {k: out[:, j] for j, k in enumerate(("gamma", "u", "tau", "sigma"))}
