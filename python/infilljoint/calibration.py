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

`extended=True` also fits the extensions of the compiled relation
(docs/theory.md, "Extensions"): phi falling with log(1 + sigma/sigma_ref),
G_gamma0 and G_gammaf as power laws of sigma/sigma_ref, dilatancy on the line
decaying with the sliding, with stress-dilatancy, and the same stress-dilatancy
rule below the line. Default: the paper's relation.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from . import _core
from . import features as F
from .data import PathData, collect_paths
from .replay import replay

TABLE2 = dict(_core.Parameters().to_dict())
#: parameters fitted by default (Table 2 without sigma_ref: sigma_ref only
#: sets the unit in which N_u0 and N_uf are quoted, it is not identifiable)
DEFAULT_FREE = ("N_gamma0", "N_gamma_dil", "G_gamma0", "G_gammaf", "N_u0", "N_uf",
                "G_u_max_plus", "G_u_max_minus", "phi_deg", "phi_c_deg")
#: the paper's fixed constants, held unless freed
CONSTANTS = ("dilatancy_unload_ratio", "normal_unload_ratio", "stiffness_decay_base", "normal_exponent")
#: the extensions beyond the paper, freed by extended=True
EXTENSIONS = ("dphi_deg", "G_gamma0_exponent", "G_gammaf_exponent", "line_dilatancy", "dilatancy_slide",
              "stress_dilatancy", "dilatancy_below_line")
PENALTY = 10.0              # normalised residual given to a path the relation cannot replay


def _scales(path: PathData) -> dict:
    """Normalisation of each quantity: its range over the path, with a floor
    (5% of the larger stress range for stresses, 1% of the gamma range or
    1e-3 of a length unit for u) so that a quantity that hardly moves (tau on
    a virgin CTD) does not turn its noise into a large residual."""
    rng = {k: float(np.ptp(getattr(path, k))) for k in ("gamma", "u", "tau", "sigma")}
    smax = max(rng["tau"], rng["sigma"], 1e-12)
    return {"tau": max(rng["tau"], 0.05 * smax), "sigma": max(rng["sigma"], 0.05 * smax),
            "u": max(rng["u"], 0.01 * rng["gamma"], 1e-3)}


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
    extended: bool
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
            "extended": self.extended,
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
        names = [k for k in d if self.extended or k not in EXTENSIONS]
        for k in names:
            v, t2 = d[k], TABLE2[k]
            if k in self.free:
                u = self.uncertainty.get(k, float("inf"))
                us = f"{u:10.3g}" if math.isfinite(u) else f"{'inf':>10s}"
                st = "fitted" if k in self.determined else f"NOT DETERMINED ({self.diagnosis.get(k, '')}); start value kept"
                if k in self.weak:
                    st = "fitted, " + self.diagnosis.get(k, "weakly determined")
            else:
                us, st = f"{'':10s}", "held"
            lines.append(f"{k:24s} {v:10.4g} {us} {t2:10.4g}  {st}")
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
        return (0.0, 10.0)
    if name in ("G_gamma0_exponent", "G_gammaf_exponent"):
        return (0.0, 0.95)
    if name == "line_dilatancy":
        return (0.0, 1.5)
    if name == "stress_dilatancy":
        return (0.05, 3.0)  # > 0: the dilatancy below the line divides by it
    if name == "dilatancy_below_line":
        return (0.0, 1.0)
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
        phis = [math.degrees(math.atan(np.percentile(F.mobilised_friction(p.tau, p.sigma), 95))) for p in cnl]
        g["phi_deg"] = float(np.clip(np.mean(phis), 10.0, 55.0))
    est = []
    for p in paths:
        if not F.is_virgin_ctd_loading(p):
            continue
        du = p.u - p.u[0]
        m = (p.sigma > 0.2 * p.sigma.max()) & (du > 0)
        if m.any():
            est.append(np.median(F.virgin_ctd_N_u0(p.sigma[m], du[m], g["sigma_ref"])))
    if est:
        g["N_u0"] = float(np.median(est))
    feats = [f for f in (F.cnd_features(p.gamma, p.tau, p.sigma) for p in paths if p.kind == "CND")
             if f and f["contractant"]]
    for k in ("N_gamma0", "G_gamma0"):
        if feats and np.median([f[k] for f in feats]) > 0:
            g[k] = float(np.median([f[k] for f in feats]))
    if feats:
        g["phi_c_deg"] = float(np.clip(np.median([f["phi_c_deg"] for f in feats]), 1.0, g["phi_deg"] - 2.0))
    return g


def extension_guess(paths: Sequence[PathData], base: dict) -> dict:
    """Start values of the extensions from the data: dphi from the largest
    mobilised friction of the CNL shears against log10(1 + sigma/sigma_ref),
    the G_gamma0 exponent from the initial CND slopes against sigma0 (log-log);
    a line dilatancy of 0.3 decaying over half the shear of the CNL legs,
    beta 0.4, half of the stress-dilatancy rate below the line (all must
    start > 0: at d0 = 0 the others are invisible)."""
    g = dict(base)
    sref = g["sigma_ref"]
    cnl = [p for p in paths if p.kind == "CNL" and p.sigma[0] > 0]
    if len(cnl) >= 2 and g.get("dphi_deg", 0.0) == 0.0:
        x = [math.log10(1.0 + p.sigma[0] / sref) for p in cnl]
        y = [F.phi_m_max_deg(p.tau, p.sigma) for p in cnl]
        slope = -np.polyfit(x, y, 1)[0]
        g["dphi_deg"] = float(np.clip(slope, 0.0, 0.9 * (g["phi_deg"] - g["phi_c_deg"]) / PHI_CAP_DECADES))
    feats = [(p.sigma[0], f["G_gamma0"]) for p in paths if p.kind == "CND" and p.sigma[0] > 0
             for f in [F.cnd_features(p.gamma, p.tau, p.sigma)] if f and f.get("G_gamma0", 0) > 0]
    if len(feats) >= 2 and g.get("G_gamma0_exponent", 0.0) == 0.0:
        a = np.log([s / sref for s, _ in feats])
        b = np.log([G for _, G in feats])
        if np.ptp(a) > 0:
            g["G_gamma0_exponent"] = float(np.clip(np.polyfit(a, b, 1)[0], 0.0, 0.9))
    if g.get("line_dilatancy", 0.0) == 0.0:
        g["line_dilatancy"] = 0.3
        span = [float(np.ptp(p.gamma)) for p in cnl] or [1.0]
        g["dilatancy_slide"] = 0.5 * float(np.median(span))
        g["stress_dilatancy"] = 0.4
    if g.get("dilatancy_below_line", 0.0) == 0.0:
        g["dilatancy_below_line"] = 0.5
    return g


PHI_CAP_DECADES = math.log10(101.0)  # the cap of the log law of phi (parameters.hpp)


def _param(d: dict):
    """Parameters from a trial point, moved inside the coupled rules the box
    bounds cannot express (phi_c < phi; phi(100 sigma_ref) > phi_c)."""
    d = dict(d)
    if d["phi_c_deg"] >= d["phi_deg"]:
        d["phi_c_deg"] = 0.999 * d["phi_deg"]
    dmax = 0.999 * (d["phi_deg"] - d["phi_c_deg"]) / PHI_CAP_DECADES
    if d.get("dphi_deg", 0.0) > dmax:
        d["dphi_deg"] = dmax
    return _core.Parameters(**d)


def calibrate(cnd=(), ctd=(), cnl=(), *, start=None, free=None, hold=None, bounds=None, weights=None,
              fix_constants=True, extended=False, tol=1e-6, max_points=60, cnl_outputs=("tau", "u"),
              guess=True, multistart=True, max_nfev=None, verbose=0) -> CalibrationResult:
    """Fits the relation's parameters to measured CND, CTD and CNL paths.

    cnd, ctd, cnl: lists of CSV paths (contract layout), dicts of arrays,
    (n, 4) arrays or PathData; any may be empty. start: Parameters or dict of
    start values (default: Table 2 refined by `initial_guess` if guess).
    free: names to fit (default DEFAULT_FREE, plus CONSTANTS if not
    fix_constants); hold: names removed from free. bounds: name -> (lo, hi).
    weights: {kind or path name: weight} multiplying a path's residuals.
    extended: also fit EXTENSIONS (start values from `extension_guess`
    where the start has them off).
    tol: integrator tolerance of the replay. max_points: rows per path used
    in the fit (evenly spread in the control variable). cnl_outputs: the
    quantities of the CNL shears fitted ("tau" alone = the friction angle
    only, as in the paper; the default also fits u(gamma)). multistart: when
    phi is free, also start from phi just above the data's largest mobilised
    friction and keep the better fit. max_nfev: evaluations per start
    (default 30 x (free + 1))."""
    from scipy.optimize import least_squares

    paths = collect_paths(cnd, ctd, cnl)
    if not paths:
        raise ValueError("calibrate: no paths given (cnd=, ctd=, cnl=)")
    names = [p.name for p in paths]
    dup = {n for n in names if names.count(n) > 1}
    for i, p in enumerate(paths):
        if p.name in dup:
            p.name = f"{p.name}#{i}"
    fit_paths = [p.subsample(max_points) for p in paths]

    base = dict(TABLE2)
    if start is not None:
        base.update(start.to_dict() if hasattr(start, "to_dict") else dict(start))
        guess = False
    s0 = initial_guess(fit_paths, base) if guess else dict(base)
    if extended:
        s0 = extension_guess(fit_paths, s0)
    free = _resolve_free(free, hold, fix_constants, extended)
    bnds, lo, hi, x0, xs = _resolve_bounds(free, s0, bounds)
    fun = _Residuals(fit_paths, s0, free, weights, cnl_outputs, tol)

    # held at their start value: parameters the paths cannot see at all (zero
    # Jacobian column at the start, e.g. G_u_max_plus on a virgin CTD), and
    # the friction angle without a shear that reaches the Mohr-Coulomb line
    blind = {i: NO_SENSITIVITY for i in _blind(fun, x0, xs, hi)}
    if not any(p.kind in ("CNL", "CNS") for p in fit_paths):
        blind.update({free.index(k): NO_FRICTION_PATH for k in ("phi_deg", "dphi_deg") if k in free})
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
        phim = max((F.phi_m_max_deg(p.tau, p.sigma) for p in fit_paths), default=0.0)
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
    ident = _identifiability(jac, xs, xfit, sol.fun, free, blind)
    return _result(_param(fun.unpack(xfit)), bool(extended), paths, fit_paths, fun, sol, free, s0, bnds, ident)


NO_SENSITIVITY = "no sensitivity: its Jacobian column is ~zero on these paths"
NO_FRICTION_PATH = ("no CNL or CNS shear among the paths: CND never reaches the Mohr-Coulomb line "
                    "(paper, section 3.3); start value kept")


def _resolve_free(free, hold, fix_constants: bool, extended: bool) -> list:
    """The names fitted: `free` (default DEFAULT_FREE, plus CONSTANTS if not
    fix_constants; plus EXTENSIONS if extended) minus `hold`; unknown names refused."""
    if free is None:
        free = list(DEFAULT_FREE) + ([] if fix_constants else list(CONSTANTS))
    elif isinstance(free, str):
        free = [f.strip() for f in free.split(",") if f.strip()]
    free = list(dict.fromkeys(free))
    if extended:
        free = list(dict.fromkeys(free + list(EXTENSIONS)))
    hold = set([hold] if isinstance(hold, str) else (hold or ()))
    free = [f for f in free if f not in hold]
    allowed = set(TABLE2)
    bad = [f for f in free + sorted(hold) if f not in allowed]
    if bad:
        raise ValueError(f"calibrate: unknown parameter(s) {', '.join(bad)}; known: {', '.join(sorted(allowed))}")
    if not free:
        raise ValueError("calibrate: no free parameter")
    return free


def _resolve_bounds(free: list, s0: dict, bounds) -> tuple:
    """(bounds by name, lo, hi, start x0 strictly inside, x_scale) of the free parameters."""
    allowed = set(TABLE2)
    bnds = {k: _default_bounds(k, s0[k]) for k in free}
    for k, v in (bounds or {}).items():
        if k not in allowed:
            raise ValueError(f"calibrate: bounds for unknown parameter {k}")
        if k in free:
            bnds[k] = (float(v[0]), float(v[1]))
            if not bnds[k][0] < bnds[k][1]:
                raise ValueError(f"calibrate: bounds of {k} must be (lo, hi) with lo < hi, got {v}")
    lo = np.array([bnds[k][0] for k in free])
    hi = np.array([bnds[k][1] for k in free])
    x0 = np.clip(np.array([s0[k] for k in free], float), lo, hi)
    x0 = np.where(x0 <= lo, lo + 1e-6 * (hi - lo), np.where(x0 >= hi, hi - 1e-6 * (hi - lo), x0))
    xs = np.maximum(np.abs(x0), 1e-3 * (hi - lo))
    return bnds, lo, hi, x0, xs


def residuals(path: PathData, pred: dict | None, scale: dict, outputs, weight: float = 1.0) -> list:
    """The least-squares residuals of one path: (prediction - data) / scale_q
    x sqrt(weight / n) per quantity q, rows after the first; PENALTY for a
    path that could not be replayed (pred None)."""
    n = len(path.gamma) - 1
    f = math.sqrt(weight / n)
    if pred is None:
        return [np.full(n, PENALTY * f) for _ in outputs]
    return [(np.asarray(pred[q])[1:] - getattr(path, q)[1:]) / scale[q] * f for q in outputs]


class _Residuals:
    """The residual vector of a parameter vector x (the free parameters):
    per path and fitted quantity, (relation - data) / scale x sqrt(w / n);
    a path the relation cannot replay gets PENALTY."""

    def __init__(self, fit_paths, s0, free, weights, cnl_outputs, tol):
        self.paths, self.s0, self.free, self.tol = fit_paths, s0, free, tol
        self.weight = {}
        for p in fit_paths:
            w = 1.0
            if weights:
                w = float(weights.get(p.name, weights.get(Path(p.name).name, weights.get(p.kind, 1.0))))
            self.weight[p.name] = w
        self.scales = {p.name: _scales(p) for p in fit_paths}
        self.outputs = {p.name: (tuple(cnl_outputs) if p.kind == "CNL" else p.outputs) for p in fit_paths}

    def unpack(self, x):
        """The parameter dict of x."""
        d = dict(self.s0)
        d.update({k: float(v) for k, v in zip(self.free, x)})
        return d

    def path(self, p: PathData, pred) -> list:
        return residuals(p, pred, self.scales[p.name], self.outputs[p.name], self.weight[p.name])

    def __call__(self, x):
        d = self.unpack(x)
        try:
            pp = _param(d)
        except ValueError:
            pp = None
        res = []
        for p in self.paths:
            pr = None
            if pp is not None:
                try:
                    pr = replay(pp, p, tol=self.tol)
                except (ValueError, RuntimeError):
                    pr = None
            res += self.path(p, pr)
        return np.concatenate(res)


def _blind(fun, x0, xs, hi) -> list:
    """Indices of the parameters whose Jacobian column is zero at the start."""
    f0 = fun(x0)
    blind = []
    for i in range(len(x0)):
        h = 1e-3 * xs[i] * (1.0 if x0[i] + 1e-3 * xs[i] <= hi[i] else -1.0)
        xp = x0.copy()
        xp[i] += h
        if not np.any(np.abs(fun(xp) - f0) > 1e-9):
            blind.append(i)
    return blind


def _identifiability(J, xs, x, r, free, blind: dict) -> dict:
    """From the Jacobian J at the optimum x (residuals r): the undetermined
    parameters (no sensitivity, held, or collinear), the uncertainties of the
    others (s^2 (J^T J)^-1), strong correlations and weakly determined ones."""
    m, n = J.shape
    Js = J * xs  # relative sensitivities
    cn = np.linalg.norm(Js, axis=0)
    diagnosis = {free[i]: why for i, why in blind.items()}
    cmax = cn.max() if cn.size else 0.0
    zero = sorted(set(blind) | {i for i in range(n) if not (cn[i] > 1e-6 * max(cmax, 1e-300)) or cn[i] < 1e-9})
    for i in zero:
        diagnosis.setdefault(free[i], NO_SENSITIVITY)
    live = [i for i in range(n) if i not in zero]
    collinear = set()
    if live:
        A = Js[:, live] / cn[live]
        _, sv, vt = np.linalg.svd(A, full_matrices=False)
        for k, sval in enumerate(sv):
            if sval < 1e-3 * sv[0]:
                group = np.flatnonzero(np.abs(vt[k]) > 0.2)
                for jj in group:
                    i = live[jj]
                    collinear.add(i)
                    others = [free[live[o]] for o in group if live[o] != i]
                    diagnosis[free[i]] = "collinear with " + (", ".join(others) or "others")
    undet = [free[i] for i in sorted(set(zero) | collinear)]
    det_idx = [i for i in range(n) if free[i] not in undet]
    s2 = float(np.sum(r ** 2)) / max(m - len(det_idx), 1)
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
                if sd[a] > 0 and sd[b] > 0 and abs(cov[a, b] / (sd[a] * sd[b])) > 0.95:
                    corr[(free[det_idx[a]], free[det_idx[b]])] = float(cov[a, b] / (sd[a] * sd[b]))
    weak = []
    for i in det_idx:
        k = free[i]
        ref = abs(x[i]) if k not in ("phi_c_deg", "dphi_deg") else max(abs(x[i]), 1.0)
        partners = [b if a == k else a for (a, b), rr in corr.items() if k in (a, b) and abs(rr) > 0.99]
        if unc[k] > 0.25 * ref:
            weak.append(k)
            diagnosis[k] = f"weakly determined: std {unc[k]:.3g} > 25% of its value"
        elif partners:
            weak.append(k)
            diagnosis[k] = "weakly determined: correlation > 0.99 with " + ", ".join(partners)
    return {"determined": [free[i] for i in det_idx], "undetermined": undet, "weak": weak,
            "diagnosis": diagnosis, "uncertainty": unc, "correlation": corr}


def _result(fitted, extended, paths, fit_paths, fun, sol, free, s0, bnds, ident) -> CalibrationResult:
    """The CalibrationResult: residuals per path with the fitted parameters."""
    resid, resid_q = {}, {}
    for p in fit_paths:
        try:
            pr = replay(fitted, p, tol=fun.tol)
        except (ValueError, RuntimeError) as e:
            resid[p.name] = float("nan")
            resid_q[p.name] = {"error": str(e)}
            continue
        sc = fun.scales[p.name]
        qs = {q: float(np.sqrt(np.mean(((np.asarray(pr[q])[1:] - getattr(p, q)[1:]) / sc[q]) ** 2)))
              for q in p.outputs}
        resid_q[p.name] = qs
        resid[p.name] = float(np.sqrt(np.mean([v ** 2 for v in qs.values()])))
    phi_m = {p.name: F.phi_m_max_deg(p.tau, p.sigma) for p in paths if p.kind == "CNL"}
    return CalibrationResult(
        parameters=fitted, uncertainty=ident["uncertainty"], residuals=resid, residuals_by_quantity=resid_q,
        determined=ident["determined"], undetermined=ident["undetermined"], weak=ident["weak"],
        diagnosis=ident["diagnosis"], free=free, start={k: float(s0[k]) for k in s0}, bounds=bnds, extended=extended,
        phi_m_cnl=phi_m,
        paths=[{"name": p.name, "kind": p.kind, "rows": len(p), "rows_fitted": len(q)}
               for p, q in zip(paths, fit_paths)],
        success=bool(sol.success), message=str(sol.message), nfev=int(sol.nfev), cost=float(sol.cost),
        correlation=ident["correlation"])
