"""Loading paths (legs), the path driver and the CSV layout of path files."""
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
    """Constant tangential displacement (oedometric): dgamma = 0, to a total
    normal displacement u or to a normal stress sigma (exactly one)."""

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
    """Constant normal displacement (constant volume): du = 0, to total gamma."""

    gamma: float

    def _leg(self):
        from ._core import Leg

        return Leg.cnd(_finite("CND gamma", self.gamma))


@dataclass(frozen=True)
class CNS:
    """Constant normal stiffness: sigma = sigma_start - K (u - u_start), to
    total gamma; K (stress/length) >= 0; K = 0 is CNL."""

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
    """Constant normal load: sigma held at its value at the leg's start."""

    gamma: float

    def _leg(self):
        from ._core import Leg

        return Leg.cnl(_finite("CNL gamma", self.gamma))


@dataclass(frozen=True)
class Mixed:
    """General mixed control to total gamma: a dtau + b dsigma + c dgamma + e du = 0."""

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
    """Rows of a driven path: row 0 is the start state, then `points` per leg."""

    gamma: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    final: "_core.Joint"
    stats: dict

    def __len__(self):
        return len(self.gamma)

    def leg(self, i: int, points: int) -> "PathResult":
        """Rows of leg i (its start row included)."""
        sl = slice(i * points, (i + 1) * points + 1)
        return PathResult(self.gamma[sl], self.u[sl], self.tau[sl], self.sigma[sl], self.final, self.stats)

    def to_csv(self, path) -> None:
        write_path(path, self.gamma, self.u, self.tau, self.sigma)


def drive(p: "_core.Parameters", legs: Sequence, start=None, tol: float = 1e-8, points: int = 200) -> PathResult:
    """Runs the legs in sequence from `start` (a Joint, or None for the
    virgin state) and returns the path. Targets are totals: a target below
    the current value runs the leg backwards."""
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
    """Writes a path file: CSV with the header gamma_mm,u_mm,tau_MPa,sigma_MPa
    (atomically: outputs.atomic_output; its folder is created if missing)."""
    with atomic_output(path) as tmp, tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        for row in zip(gamma, u, tau, sigma):
            w.writerow([f"{v:.10g}" for v in row])


def read_path(path) -> dict:
    """Reads a path file in the contract layout; returns numpy arrays keyed
    gamma, u, tau, sigma. Raises ValueError naming the file and the problem
    (missing columns, non-numeric or non-finite values, fewer than 2 rows)."""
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
