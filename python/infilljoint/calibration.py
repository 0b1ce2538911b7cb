"""Least-squares calibration of the relation on measured paths.

The paper (Duriez, Darve & Donze, section 4) fitted its eleven parameters by
trial and error. `calibrate` fits them by least squares on the relation's own
responses along the measured paths: every path is replayed with the relation
from its first row (the leg's start state), with the path's control variable
prescribed, and the predicted quantities are compared with the measured ones:

    CTD  dgamma = 0, u prescribed          -> tau(u), sigma(u)
    CND  du = 0, gamma prescribed          -> tau(gamma), sigma(gamma)
    CNL  sigma held, gamma prescribed      -> tau(gamma), u(gamma)
    CNS  sigma = sigma0 - K (u - u0)       -> tau(gamma), sigma(gamma)

(CNS is accepted for `replay` and validation; `calibrate` takes CTD, CND and
CNL as the paper does: CNL gives the macroscopic friction angle through the
mobilised friction tau/sigma of the shear, section 3.3.)

Residuals are normalised by the range of each measured quantity over its path
(with a floor, see `_scales`) and weighted by 1/sqrt(n) so that every path and
quantity counts equally whatever its sampling. The optimiser is
scipy.optimize.least_squares (trust region reflective, bounds, x_scale). The
uncertainty of each parameter is the square root of the diagonal of
s^2 (J^T J)^-1 at the optimum, s^2 = sum(r^2)/(m - n). Parameters whose
Jacobian column is ~zero (the data cannot see them) or lies in a near null
space of J (collinear with others) are reported as undetermined, with the
reason; they keep their start value, which the report says.

Optional extension `phi_law="log"`: phi(sigma) = phi_deg - dphi_deg *
log10(sigma / sigma_ref) (clamped to [phi_c_deg + 0.5, 80] deg and sigma >=
0.1 sigma_ref), with dphi_deg fitted too. The compiled relation has a constant
phi, so the replay updates phi at the start of every increment between data
rows (explicit in sigma, projected back onto the Mohr-Coulomb line if the new
line lies below the state). Default: the paper's constant phi.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from . import _core
from .paths import CND, CNL, CNS, CTD, HEADER, drive, read_path

KINDS = ("CTD", "CND", "CNL", "CNS")
TABLE2 = dict(_core.Parameters().to_dict())
#: parameters fitted by default (Table 2 without sigma_ref: sigma_ref only
#: sets the unit in which N_u0 and N_uf are quoted, it is not identifiable)
DEFAULT_FREE = ("N_gamma0", "N_gamma_dil", "G_gamma0", "G_gammaf", "N_u0", "N_uf",
                "G_u_max_plus", "G_u_max_minus", "phi_deg", "phi_c_deg")
#: the paper's fixed constants, held unless freed
CONSTANTS = ("dilatancy_unload_ratio", "normal_unload_ratio", "stiffness_decay_base", "normal_exponent")
MIN_POINTS = 3
TAU0_NOISE = 0.01           # |tau0| below this x max sigma of the path is taken as 0
MONOTONIC_JITTER = 1e-3     # tolerated step back of the control variable, x its span
LOG_PHI_SIGMA_FLOOR = 0.1   # x sigma_ref, floor of sigma in the log law
PENALTY = 10.0              # normalised residual given to a path the relation cannot replay


# --------------------------------------------------------------------- data

@dataclass
class PathData:
    """One measured leg in the contract layout, with its kind."""

    name: str
    kind: str
    gamma: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    stiffness: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def control(self) -> np.ndarray:
        return self.u if self.kind == "CTD" else self.gamma

    @property
    def outputs(self) -> tuple:
        """The two predicted quantities of this kind of path."""
        return {"CTD": ("tau", "sigma"), "CND": ("tau", "sigma"), "CNL": ("tau", "u"),
                "CNS": ("tau", "sigma")}[self.kind]

    def __len__(self):
        return len(self.gamma)

    def subsample(self, max_points: int | None) -> "PathData":
        """At most max_points rows, evenly spread in the control variable
        (first and last row kept); consecutive repeats of the control dropped."""
        c = self.control
        keep = np.ones(len(c), bool)
        keep[1:] = np.diff(c) != 0
        idx = np.flatnonzero(keep)
        if max_points and len(idx) > max_points:
            cc = c[idx]
            targets = np.linspace(cc[0], cc[-1], max_points)
            order = np.argsort(cc) if cc[-1] >= cc[0] else np.argsort(-cc)
            pos = np.searchsorted(cc[order] if cc[-1] >= cc[0] else -cc[order],
                                  targets if cc[-1] >= cc[0] else -targets)
            pos = np.clip(pos, 0, len(idx) - 1)
            sel = np.unique(np.concatenate(([0], order[pos], [len(idx) - 1])))
            idx = idx[sel]
        return PathData(self.name, self.kind, self.gamma[idx], self.u[idx], self.tau[idx],
                        self.sigma[idx], self.stiffness, self.info)


def _as_arrays(src, name: str) -> dict:
    if isinstance(src, (str, Path)):
        return read_path(src)
    if isinstance(src, PathData):
        return {k: np.asarray(getattr(src, k), float) for k in ("gamma", "u", "tau", "sigma")}
    if hasattr(src, "gamma") and hasattr(src, "tau") and not isinstance(src, dict):  # PathResult
        return {k: np.asarray(getattr(src, k), float) for k in ("gamma", "u", "tau", "sigma")}
    if isinstance(src, dict):
        alias = {"gamma": ("gamma", "gamma_mm"), "u": ("u", "u_mm"), "tau": ("tau", "tau_MPa"),
                 "sigma": ("sigma", "sigma_MPa")}
        out = {}
        for k, names in alias.items():
            hit = next((n for n in names if n in src), None)
            if hit is None:
                raise ValueError(f"{name}: missing column {k} (expected {','.join(HEADER)})")
            out[k] = np.asarray(src[hit], float).ravel()
        return out
    a = np.asarray(src, float)
    if a.ndim != 2 or a.shape[1] != 4:
        raise ValueError(f"{name}: an array path must have shape (n, 4) with columns {','.join(HEADER)}, "
                         f"got {a.shape}")
    return {"gamma": a[:, 0], "u": a[:, 1], "tau": a[:, 2], "sigma": a[:, 3]}


def load_path(src, kind: str, name: str | None = None, stiffness: float | None = None,
              info: dict | None = None) -> PathData:
    """A path from a CSV file (contract layout), a dict of arrays (keys
    gamma, u, tau, sigma or the CSV headers), an (n, 4) array, a PathResult or
    a PathData; checked: all columns present, same length, finite, at least
    MIN_POINTS rows, control variable (u for CTD, gamma otherwise) monotonic
    and moving. Errors are ValueError naming the file (or `name`)."""
    kind = str(kind).upper()
    if kind not in KINDS:
        raise ValueError(f"path kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if name is None:
        name = str(src) if isinstance(src, (str, Path)) else getattr(src, "name", f"<{kind} array>")
    d = _as_arrays(src, name)
    n = {k: len(v) for k, v in d.items()}
    if len(set(n.values())) != 1:
        raise ValueError(f"{name}: columns have different lengths {n}")
    for k, v in d.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ValueError(f"{name}: non-finite value (NaN or inf) in column {k} at data row {bad[0] + 1}")
    rows = len(d["gamma"])
    if rows < MIN_POINTS:
        raise ValueError(f"{name}: too few points: {rows} rows, calibration needs at least {MIN_POINTS}")
    if stiffness is None and isinstance(src, PathData):
        stiffness = src.stiffness
    p = PathData(name, kind, d["gamma"], d["u"], d["tau"], d["sigma"], float(stiffness or 0.0), dict(info or {}))
    c = p.control
    cname = "u" if kind == "CTD" else "gamma"
    dc = np.diff(c)
    span = abs(c[-1] - c[0])
    if span == 0.0:
        raise ValueError(f"{name}: the control variable {cname} of a {kind} path does not move "
                         f"(first = last = {c[0]:g})")
    sgn = math.copysign(1.0, c[-1] - c[0])
    # measured control variables may jitter; a step back of less than
    # MONOTONIC_JITTER x span below the running extreme is smoothed out (the
    # control is replaced by its running max/min), anything larger is an error
    env = sgn * np.maximum.accumulate(sgn * c)
    back = np.flatnonzero(env - c > MONOTONIC_JITTER * span) if sgn > 0 else np.flatnonzero(c - env > MONOTONIC_JITTER * span)
    if back.size:
        i = max(int(back[0]) - 1, 0)
        raise ValueError(f"{name}: control variable {cname} of a {kind} path is not monotonic: "
                         f"{c[i]:g} -> {c[i + 1]:g} at data rows {i + 1}-{i + 2} (one leg per file: "
                         f"split loading and unloading)")
    if np.any(sgn * dc < 0):
        if kind == "CTD":
            p.u = env
        else:
            p.gamma = env
    if kind == "CNS" and not (p.stiffness >= 0.0 and math.isfinite(p.stiffness)):
        raise ValueError(f"{name}: CNS needs a normal stiffness K >= 0, got {p.stiffness}")
    return p


def _collect(cnd, ctd, cnl, cns=()) -> list:
    out = []
    for kind, items in (("CND", cnd), ("CTD", ctd), ("CNL", cnl), ("CNS", cns)):
        if items is None:
            continue
        if isinstance(items, (str, Path, dict, PathData)) or (isinstance(items, np.ndarray) and items.ndim == 2):
            items = [items]
        for i, it in enumerate(items):
            if isinstance(it, PathData):
                out.append(it if it.kind == kind else load_path(it, kind))
            else:
                nm = str(it) if isinstance(it, (str, Path)) else f"{kind.lower()}[{i}]"
                K = it.get("stiffness", it.get("K")) if isinstance(it, dict) else None
                out.append(load_path(it, kind, name=nm, stiffness=K))
    return out


# ------------------------------------------------------------------- replay

def _phi_at(law: dict | None, p_dict: dict, sigma: float) -> float:
    if not law:
        return p_dict["phi_deg"]
    s = max(sigma, LOG_PHI_SIGMA_FLOOR * p_dict["sigma_ref"])
    phi = p_dict["phi_deg"] - law["dphi_deg"] * math.log10(s / p_dict["sigma_ref"])
    return min(max(phi, p_dict["phi_c_deg"] + 0.5), 80.0)


def _leg(kind: str, target: float, K: float):
    if kind == "CTD":
        return CTD(u=target)
    if kind == "CND":
        return CND(gamma=target)
    if kind == "CNL":
        return CNL(gamma=target)
    return CNS(gamma=target, stiffness=K)


def _start_state(path: PathData, phi_deg: float) -> tuple:
    """(tau, sigma, u, gamma, opening) of the path's first row, made
    admissible: sigma < 0 -> 0; |tau| below TAU0_NOISE x the path's largest
    sigma -> 0 (the measurement noise of a nominally unsheared state, which
    the relation would otherwise amplify through G_u f(x)); tau clipped onto
    the Mohr-Coulomb line of phi_deg."""
    sigma0 = max(float(path.sigma[0]), 0.0)
    tau0 = float(path.tau[0])
    if abs(tau0) <= TAU0_NOISE * max(float(np.max(np.abs(path.sigma))), 1e-300):
        tau0 = 0.0
    t = math.tan(math.radians(phi_deg)) * sigma0
    tau0 = min(max(tau0, -t), t)
    return (tau0, sigma0, float(path.u[0]), float(path.gamma[0]), 0.0)


def replay(p, path: PathData, tol: float = 1e-6, phi_law: dict | None = None) -> dict:
    """The relation's response along `path` from its first row, at the
    path's rows: dict of arrays gamma, u, tau, sigma. The start state is the
    first row made admissible (see _start_state). phi_law: None or
    {"kind": "log", "dphi_deg": ...}: phi is then set from sigma at the start
    of every increment between rows."""
    targets = path.control[1:]
    legs = [_leg(path.kind, float(t), path.stiffness)._leg() for t in targets]
    if not phi_law:
        g, u, t, sg, _fin, _st = _core._drive(p, legs, _start_state(path, p.phi_deg), tol, 1)
        return {"gamma": g, "u": u, "tau": t, "sigma": sg}
    base = p.to_dict()
    q = _core.Parameters(**base)
    q.phi_deg = _phi_at(phi_law, base, max(float(path.sigma[0]), 0.0))
    state = _start_state(path, q.phi_deg)
    rows = [state[:4]]
    for lt in legs:
        q.phi_deg = _phi_at(phi_law, base, state[1])
        tl = math.tan(math.radians(q.phi_deg)) * state[1]
        state = (min(max(state[0], -tl), tl),) + tuple(state[1:])
        *_arrs, fin, _st = _core._drive(q, [lt], state, tol, 1)
        state = tuple(fin)
        rows.append(state[:4])
    a = np.array(rows)
    return {"tau": a[:, 0], "sigma": a[:, 1], "u": a[:, 2], "gamma": a[:, 3]}


def _scales(path: PathData) -> dict:
    """Normalisation of each quantity: its range over the path, with a floor
    (5% of the larger stress range for stresses, 1% of the gamma range or
    1e-3 of a length unit for u) so that a quantity that hardly moves (tau on
    a virgin CTD) does not turn its noise into a large residual."""
    rng = {k: float(np.ptp(getattr(path, k))) for k in ("gamma", "u", "tau", "sigma")}
    smax = max(rng["tau"], rng["sigma"], 1e-12)
    return {"tau": max(rng["tau"], 0.05 * smax), "sigma": max(rng["sigma"], 0.05 * smax),
            "u": max(rng["u"], 0.01 * rng["gamma"], 1e-3)}


def normalized_rms(path: PathData, pred: dict) -> dict:
    """RMS of (relation - data) over the path's rows after the first, divided
    by the range of the data quantity (validation measure): dict quantity -> value."""
    out = {}
    for q in path.outputs:
        d = getattr(path, q)[1:]
        rng = float(np.ptp(getattr(path, q)))
        e = np.asarray(pred[q])[1:] - d
        out[q] = float(np.sqrt(np.mean(e ** 2)) / rng) if rng > 0 else float("nan")
    return out


# -------------------------------------------------------------- calibration

@dataclass
class CalibrationResult:
    """Result of `calibrate`: fitted parameters, uncertainties, residuals and
    identifiability. `uncertainty[name]` is one standard deviation (inf for an
    undetermined parameter); `residuals[path]` is the RMS of the normalised
    residuals of that path (both quantities), `residuals_by_quantity[path]`
    per quantity."""

    parameters: "_core.Parameters"
    uncertainty: dict
    residuals: dict
    residuals_by_quantity: dict
    determined: list
    undetermined: list
    weak: list
    diagnosis: dict
    free: list
    start: dict
    bounds: dict
    phi_law: dict | None
    phi_m_cnl: dict
    paths: list
    success: bool
    message: str
    nfev: int
    cost: float
    correlation: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "parameters": self.parameters.to_dict(),
            "uncertainty": {k: (v if math.isfinite(v) else None) for k, v in self.uncertainty.items()},
            "table2": {k: TABLE2[k] for k in self.parameters.to_dict()},
            "start": self.start,
            "free": self.free,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "determined": self.determined,
            "undetermined": self.undetermined,
            "weak": self.weak,
            "diagnosis": self.diagnosis,
            "phi_law": self.phi_law,
            "phi_m_max_cnl_deg": self.phi_m_cnl,
            "residuals": self.residuals,
            "residuals_by_quantity": self.residuals_by_quantity,
            "paths": self.paths,
            "success": self.success,
            "message": self.message,
            "nfev": self.nfev,
            "cost": self.cost,
        }

    def to_json(self, path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(self.to_dict(), indent=2))

    def report(self) -> str:
        d = self.parameters.to_dict()
        lines = ["Calibration of the relation (least squares on the relation's responses)", ""]
        lines.append(f"{'parameter':24s} {'fitted':>10s} {'+/- 1 std':>10s} {'Table 2':>10s}  status")
        names = list(d)
        if self.phi_law:
            names.append("dphi_deg")
        for k in names:
            v = d[k] if k in d else self.phi_law["dphi_deg"]
            t2 = TABLE2.get(k, 0.0 if k == "dphi_deg" else float("nan"))
            if k in self.free:
                u = self.uncertainty.get(k, float("inf"))
                us = f"{u:10.3g}" if math.isfinite(u) else f"{'inf':>10s}"
                st = "fitted" if k in self.determined else f"NOT DETERMINED ({self.diagnosis.get(k, '')}); start value kept"
                if k in self.weak:
                    st = "fitted, " + self.diagnosis.get(k, "weakly determined")
            else:
                us, st = f"{'':10s}", "held"
            lines.append(f"{k:24s} {v:10.4g} {us} {t2:10.4g}  {st}")
        if self.phi_law:
            lines.append(f"phi law: phi(sigma) = phi_deg - dphi_deg log10(sigma/sigma_ref), "
                         f"dphi_deg = {self.phi_law['dphi_deg']:.4g}")
        if self.phi_m_cnl:
            lines += ["", "max mobilised friction angle of the CNL shears (paper 3.3): " +
                      ", ".join(f"{Path(k).name} {v:.2f} deg" for k, v in self.phi_m_cnl.items())]
        lines += ["", "normalised RMS residual per path (relation - data)/range:"]
        for k, v in self.residuals.items():
            q = ", ".join(f"{a} {b:.4f}" for a, b in self.residuals_by_quantity[k].items())
            lines.append(f"  {Path(k).name:40s} {v:.4f}   ({q})")
        if self.undetermined:
            lines += ["", "undetermined by these paths: " + ", ".join(self.undetermined)]
        if self.correlation:
            lines += ["strongly correlated pairs (|r| > 0.95): " +
                      ", ".join(f"{a}/{b} {r:+.3f}" for (a, b), r in self.correlation.items())]
        lines += ["", f"optimizer: {'converged' if self.success else 'NOT converged'} ({self.message}), "
                      f"{self.nfev} evaluations, cost {self.cost:.4g}"]
        return "\n".join(lines)


def _default_bounds(name: str, v: float) -> tuple:
    if name == "phi_deg":
        return (5.0, 60.0)
    if name == "phi_c_deg":
        return (0.0, 45.0)
    if name == "dphi_deg":
        return (-15.0, 15.0)
    if name in ("dilatancy_unload_ratio", "normal_unload_ratio"):
        return (1.0, 30.0)
    if name == "stiffness_decay_base":
        return (1.05, 1e4)
    if name == "normal_exponent":
        return (0.01, 0.95)
    if name == "sigma_ref":
        return (v / 100, v * 100)
    return (max(v / 30.0, 1e-6), max(v, 1e-6) * 30.0)


def initial_guess(paths: Sequence[PathData], base: dict | None = None) -> dict:
    """Start values from the data, in the spirit of the paper's reading of
    the curves: phi from the largest mobilised friction of the CNL shears,
    N_u0 from the closed form of the virgin CTD loading, N_gamma0 / G_gamma0
    from the initial CND slopes, phi_c from tau/sigma at the minimum of sigma
    on CND. Anything the data do not show stays at `base` (Table 2)."""
    g = dict(base or TABLE2)
    cnl = [p for p in paths if p.kind == "CNL" and p.sigma[0] > 0]
    if cnl:
        phis = [math.degrees(math.atan(np.percentile(p.tau[1:] / np.maximum(p.sigma[1:], 1e-12), 95))) for p in cnl]
        g["phi_deg"] = float(np.clip(np.mean(phis), 10.0, 55.0))
    virgin = [p for p in paths if p.kind == "CTD" and abs(p.tau[0]) < 1e-9 + 0.02 * max(np.ptp(p.sigma), 1e-12)
              and p.sigma[0] < 0.05 * p.sigma.max() and p.u[-1] > p.u[0]]
    est = []
    for p in virgin:
        du = p.u - p.u[0]
        m = (p.sigma > 0.2 * p.sigma.max()) & (du > 0)
        if m.any():
            est.append(np.median(1.5 * g["sigma_ref"] ** (1 / 3) * p.sigma[m] ** (2 / 3) / du[m]))
    if est:
        g["N_u0"] = float(np.median(est))
    cnd = [p for p in paths if p.kind == "CND" and p.sigma[0] > 0 and p.gamma[-1] > p.gamma[0]]
    ng, gg, pc = [], [], []
    for p in cnd:
        i = int(np.argmin(p.sigma))
        dg = p.gamma - p.gamma[0]
        if i >= 2 and dg[i] > 0:
            ng.append(-(p.sigma[i] - p.sigma[0]) / dg[i])
            pc.append(math.degrees(math.atan(p.tau[i] / max(p.sigma[i], 1e-12))))
            k = max(2, i // 4)
            gg.append((p.tau[k] - p.tau[0]) / max(dg[k], 1e-12))
    if ng and np.median(ng) > 0:
        g["N_gamma0"] = float(np.median(ng))
    if gg and np.median(gg) > 0:
        g["G_gamma0"] = float(np.median(gg))
    if pc:
        g["phi_c_deg"] = float(np.clip(np.median(pc), 1.0, g["phi_deg"] - 2.0))
    return g


def _phi_m_max(p: PathData) -> float:
    """Largest mobilised friction angle atan(|tau|/sigma) of a path, over
    rows with sigma above 5% of the path's largest (noise at small sigma)."""
    m = p.sigma > 0.05 * max(p.sigma.max(), 1e-12)
    if not m.any():
        return 0.0
    return float(np.degrees(np.arctan(np.max(np.abs(p.tau[m]) / p.sigma[m]))))


def _param(d: dict):
    d = dict(d)
    if d["phi_c_deg"] >= d["phi_deg"]:
        d["phi_c_deg"] = 0.999 * d["phi_deg"]
    return _core.Parameters(**d)


def calibrate(cnd=(), ctd=(), cnl=(), *, start=None, free=None, hold=None, bounds=None, weights=None,
              fix_constants=True, phi_law=None, tol=1e-6, max_points=60, cnl_outputs=("tau", "u"),
              guess=True, multistart=True, max_nfev=None, verbose=0) -> CalibrationResult:
    """Fits the relation's parameters to measured CND, CTD and CNL paths.

    cnd, ctd, cnl: lists of CSV paths (contract layout), dicts of arrays,
    (n, 4) arrays or PathData; any may be empty. start: Parameters or dict of
    start values (default: Table 2 refined by `initial_guess` if guess).
    free: names to fit (default DEFAULT_FREE, plus CONSTANTS if not
    fix_constants); hold: names removed from free. bounds: name -> (lo, hi).
    weights: {kind or path name: weight} multiplying a path's residuals.
    phi_law: None (constant phi, the paper) or "log" (see module doc).
    tol: integrator tolerance of the replay. max_points: rows per path used
    in the fit (evenly spread in the control variable). cnl_outputs: the
    quantities of the CNL shears fitted ("tau" alone = the friction angle
    only, as in the paper; the default also fits u(gamma)). multistart: when
    phi is free, also start from phi just above the data's largest mobilised
    friction and keep the better fit. max_nfev: evaluations per start
    (default 30 x (free + 1))."""
    from scipy.optimize import least_squares

    paths = _collect(cnd, ctd, cnl)
    if not paths:
        raise ValueError("calibrate: no paths given (cnd=, ctd=, cnl=)")
    names = [p.name for p in paths]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        for i, p in enumerate(paths):
            if p.name in dup:
                p.name = f"{p.name}#{i}"
    fit_paths = [p.subsample(max_points) for p in paths]

    base = dict(TABLE2)
    if start is not None:
        base.update(start.to_dict() if hasattr(start, "to_dict") else dict(start))
        if guess and start is not None:
            guess = False
    s0 = initial_guess(fit_paths, base) if guess else dict(base)
    law = None
    if phi_law not in (None, "constant", "log"):
        raise ValueError(f"phi_law must be None, 'constant' or 'log', got {phi_law!r}")
    if phi_law == "log":
        law = {"kind": "log", "dphi_deg": float(s0.get("dphi_deg", 0.0))}
        s0["dphi_deg"] = law["dphi_deg"]

    if free is None:
        free = list(DEFAULT_FREE) + ([] if fix_constants else list(CONSTANTS))
    elif isinstance(free, str):
        free = [f.strip() for f in free.split(",") if f.strip()]
    free = list(dict.fromkeys(free))
    if law and "dphi_deg" not in free:
        free.append("dphi_deg")
    hold = set([hold] if isinstance(hold, str) else (hold or ()))
    free = [f for f in free if f not in hold]
    allowed = set(TABLE2) | ({"dphi_deg"} if law else set())
    bad = [f for f in free if f not in allowed]
    if bad:
        raise ValueError(f"calibrate: unknown parameter(s) {', '.join(bad)}; known: {', '.join(sorted(allowed))}")
    if not free:
        raise ValueError("calibrate: no free parameter")
    bnds = {k: _default_bounds(k, s0[k]) for k in free}
    for k, v in (bounds or {}).items():
        if k not in allowed:
            raise ValueError(f"calibrate: bounds for unknown parameter {k}")
        if k in free:
            bnds[k] = (float(v[0]), float(v[1]))
    lo = np.array([bnds[k][0] for k in free])
    hi = np.array([bnds[k][1] for k in free])
    x0 = np.clip(np.array([s0[k] for k in free], float), lo, hi)
    x0 = np.where(x0 <= lo, lo + 1e-6 * (hi - lo), np.where(x0 >= hi, hi - 1e-6 * (hi - lo), x0))
    xs = np.maximum(np.abs(x0), 1e-3 * (hi - lo))

    wts = {}
    for p in fit_paths:
        w = 1.0
        if weights:
            w = float(weights.get(p.name, weights.get(Path(p.name).name, weights.get(p.kind, 1.0))))
        wts[p.name] = w
    scales = {p.name: _scales(p) for p in fit_paths}
    outs = {p.name: (tuple(cnl_outputs) if p.kind == "CNL" else p.outputs) for p in fit_paths}

    def unpack(x):
        d = dict(s0)
        d.update({k: float(v) for k, v in zip(free, x)})
        lw = {"kind": "log", "dphi_deg": d.pop("dphi_deg")} if law else None
        d.pop("dphi_deg", None)
        return d, lw

    def path_residuals(p: PathData, pr, lw):
        sc = scales[p.name]
        res = []
        for q in outs[p.name]:
            n = len(p.gamma) - 1
            f = math.sqrt(wts[p.name] / n)
            if pr is None:
                res.append(np.full(n, PENALTY * f))
            else:
                res.append((np.asarray(pr[q])[1:] - getattr(p, q)[1:]) / sc[q] * f)
        return res

    def fun(x):
        d, lw = unpack(x)
        try:
            pp = _param(d)
        except ValueError:
            pp = None
        res = []
        for p in fit_paths:
            pr = None
            if pp is not None:
                try:
                    pr = replay(pp, p, tol=tol, phi_law=lw)
                except (ValueError, RuntimeError):
                    pr = None
            res += path_residuals(p, pr, lw)
        return np.concatenate(res)

    # parameters the paths cannot see at all (zero Jacobian column at the
    # start, e.g. G_u_max_plus on a virgin CTD) are held at their start value
    f0 = fun(x0)
    blind = []
    for i in range(len(free)):
        h = 1e-3 * xs[i] * (1.0 if x0[i] + 1e-3 * xs[i] <= hi[i] else -1.0)
        xp = x0.copy()
        xp[i] += h
        if not np.any(np.abs(fun(xp) - f0) > 1e-9):
            blind.append(i)
    act = [i for i in range(len(free)) if i not in blind]
    if not act:
        raise ValueError("calibrate: the given paths are insensitive to every free parameter "
                         f"({', '.join(free)})")

    def fun_act(xa):
        x = x0.copy()
        x[act] = xa
        return fun(x)

    # Start points: the given one and, when phi is free, one with phi just
    # above the largest mobilised friction of the data (every measured state
    # must lie in the Mohr-Coulomb domain; from below, the start states of
    # sheared CTD legs are clipped onto a too-low line and the fit can stall
    # in a local minimum).
    starts = [x0[act]]
    if multistart and "phi_deg" in free and free.index("phi_deg") in act:
        ip = act.index(free.index("phi_deg"))
        phim = max((_phi_m_max(p) for p in fit_paths), default=0.0)
        alt = x0[act].copy()
        alt[ip] = float(np.clip(phim + 1.0, lo[act][ip], hi[act][ip]))
        if abs(alt[ip] - starts[0][ip]) > 0.5:
            starts.append(alt)
    sol = None
    for xa0 in starts:
        s_ = least_squares(fun_act, xa0, bounds=(lo[act], hi[act]), x_scale=xs[act], diff_step=1e-4,
                           method="trf", xtol=1e-8, ftol=1e-8, gtol=1e-8,
                           max_nfev=max_nfev or 30 * (len(act) + 1), verbose=verbose)
        if sol is None or s_.cost < sol.cost:
            nfev = s_.nfev + (sol.nfev if sol is not None else 0)
            sol = s_
            sol.nfev = nfev
    xfit = x0.copy()
    xfit[act] = sol.x
    jac = np.zeros((len(sol.fun), len(free)))
    jac[:, act] = sol.jac
    sol.x, sol.jac = xfit, jac
    d, lw = unpack(sol.x)
    fitted = _param(d)

    # identifiability and uncertainty from the Jacobian at the optimum
    J = np.asarray(sol.jac, float)
    m, n = J.shape
    Js = J * xs  # relative sensitivities
    cn = np.linalg.norm(Js, axis=0)
    diagnosis = {}
    cmax = cn.max() if cn.size else 0.0
    zero = sorted(set(blind) | {i for i in range(n) if not (cn[i] > 1e-6 * max(cmax, 1e-300)) or cn[i] < 1e-9})
    for i in zero:
        diagnosis[free[i]] = "no sensitivity: its Jacobian column is ~zero on these paths"
    live = [i for i in range(n) if i not in zero]
    collinear = set()
    if live:
        A = Js[:, live] / cn[live]
        _, sv, vt = np.linalg.svd(A, full_matrices=False)
        for k, s in enumerate(sv):
            if s < 1e-3 * sv[0]:
                for jj in np.flatnonzero(np.abs(vt[k]) > 0.2):
                    i = live[jj]
                    collinear.add(i)
                    others = [free[live[o]] for o in np.flatnonzero(np.abs(vt[k]) > 0.2) if live[o] != i]
                    diagnosis[free[i]] = "collinear with " + (", ".join(others) or "others")
    undet = [free[i] for i in sorted(set(zero) | collinear)]
    det_idx = [i for i in range(n) if free[i] not in undet]
    dof = max(m - len(det_idx), 1)
    s2 = float(np.sum(sol.fun ** 2)) / dof
    unc = {k: float("inf") for k in free}
    corr = {}
    if det_idx:
        Jd = J[:, det_idx]
        cov = np.linalg.pinv(Jd.T @ Jd) * s2
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
        for a, i in enumerate(det_idx):
            unc[free[i]] = float(sd[a])
        for a in range(len(det_idx)):
            for b in range(a + 1, len(det_idx)):
                if sd[a] > 0 and sd[b] > 0:
                    r = cov[a, b] / (sd[a] * sd[b])
                    if abs(r) > 0.95:
                        corr[(free[det_idx[a]], free[det_idx[b]])] = float(r)
    weak = []
    for i in det_idx:
        k = free[i]
        v = sol.x[i]
        ref = abs(v) if k not in ("phi_c_deg", "dphi_deg") else max(abs(v), 1.0)
        partners = [b if a == k else a for (a, b), r in corr.items() if k in (a, b) and abs(r) > 0.99]
        if unc[k] > 0.25 * ref:
            weak.append(k)
            diagnosis[k] = f"weakly determined: std {unc[k]:.3g} > 25% of its value"
        elif partners:
            weak.append(k)
            diagnosis[k] = "weakly determined: correlation > 0.99 with " + ", ".join(partners)
    determined = [free[i] for i in det_idx]

    # residuals per path with the fitted parameters
    resid, resid_q = {}, {}
    for p in fit_paths:
        try:
            pr = replay(fitted, p, tol=tol, phi_law=lw)
        except (ValueError, RuntimeError) as e:
            resid[p.name] = float("nan")
            resid_q[p.name] = {"error": str(e)}
            continue
        sc = scales[p.name]
        qs = {q: float(np.sqrt(np.mean(((np.asarray(pr[q])[1:] - getattr(p, q)[1:]) / sc[q]) ** 2)))
              for q in p.outputs}
        resid_q[p.name] = qs
        resid[p.name] = float(np.sqrt(np.mean([v ** 2 for v in qs.values()])))
    phi_m = {}
    for p in paths:
        if p.kind == "CNL":
            s = np.maximum(p.sigma, 1e-12)
            phi_m[p.name] = float(np.degrees(np.arctan(np.max(p.tau / s))))
    return CalibrationResult(
        parameters=fitted, uncertainty=unc, residuals=resid, residuals_by_quantity=resid_q,
        determined=determined, undetermined=undet, weak=weak, diagnosis=diagnosis, free=free,
        start={k: float(s0[k]) for k in s0}, bounds=bnds, phi_law=lw, phi_m_cnl=phi_m,
        paths=[{"name": p.name, "kind": p.kind, "rows": len(p), "rows_fitted": len(q)}
               for p, q in zip(paths, fit_paths)],
        success=bool(sol.success), message=str(sol.message), nfev=int(sol.nfev), cost=float(sol.cost),
        correlation=corr)


# ---------------------------------------------------------------------- CLI

def main_calibrate(argv=None) -> int:
    """`infilljoint calibrate DIR_OR_FILES... [--free NAME,...] [--out DIR]`:
    fits the relation to the CND, CTD and calibration CNL legs (a folder with
    index.json, or CSV files whose kind is in an index.json beside them or in
    their name: ctd_*, cnd_*, cnl_*), prints the fitted parameters with their
    uncertainties beside Table 2 and writes calibration.json."""
    import argparse
    import sys

    from .validation import load_dataset, load_files, split

    ap = argparse.ArgumentParser(prog="infilljoint calibrate", description=main_calibrate.__doc__)
    ap.add_argument("inputs", nargs="+", help="data folder(s) and/or CSV files")
    ap.add_argument("--free", default=None, help="comma-separated parameters to fit (default: "
                    + ",".join(DEFAULT_FREE) + ")")
    ap.add_argument("--hold", default=None, help="comma-separated parameters to hold")
    ap.add_argument("--free-constants", action="store_true",
                    help="also fit " + ", ".join(CONSTANTS) + " (held at 3.5, 2.7, 20, 1/3 by default)")
    ap.add_argument("--phi-law", choices=("constant", "log"), default="constant")
    ap.add_argument("--cnl-calibration", default=None,
                    help="for a folder: sigma0 values of the CNL shears to use (default: lowest and highest, "
                         "the others are left for `infilljoint validate`); 'all' uses every CNL leg")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--max-points", type=int, default=60)
    ap.add_argument("--out", default=".", help="folder for calibration.json (default: current folder)")
    a = ap.parse_args(argv)
    try:
        paths = []
        files = []
        for inp in a.inputs:
            if Path(inp).is_dir():
                paths += load_dataset(inp)
            else:
                files.append(inp)
        if files:
            paths += load_files(files)
        if a.cnl_calibration == "all":
            cal = {"cnd": [p for p in paths if p.kind == "CND"], "ctd": [p for p in paths if p.kind == "CTD"],
                   "cnl": [p for p in paths if p.kind == "CNL"]}
        else:
            cc = [float(s) for s in a.cnl_calibration.split(",")] if a.cnl_calibration else None
            cal, _ = split(paths, cc)
            if files and not any(Path(i).is_dir() for i in a.inputs) and cc is None:
                cal["cnl"] = [p for p in paths if p.kind == "CNL"]  # explicit files: use all given
        n = {k: len(v) for k, v in cal.items()}
        print(f"calibration paths: {n['cnd']} CND, {n['ctd']} CTD, {n['cnl']} CNL")
        fit = calibrate(cnd=cal["cnd"], ctd=cal["ctd"], cnl=cal["cnl"],
                        free=a.free.split(",") if a.free else None, hold=a.hold.split(",") if a.hold else None,
                        fix_constants=not a.free_constants, phi_law=None if a.phi_law == "constant" else "log",
                        tol=a.tol, max_points=a.max_points)
    except (ValueError, OSError) as e:
        print(f"infilljoint calibrate: error: {e}", file=sys.stderr)
        return 2
    print(fit.report())
    out = Path(a.out) / "calibration.json"
    fit.to_json(out)
    print(f"\nwritten: {out}")
    return 0 if fit.success else 1
