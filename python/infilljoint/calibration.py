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

Every kind is fitted (the paper used CTD, CND and CNL: CNL gives the
macroscopic friction angle through the mobilised friction tau/sigma of the
shear, section 3.3; a CNS shear reaches the same line), shear unload-reload
legs (gamma going back) included; each leg carries its own weight.

Residuals are normalised by the range of each measured quantity over its path
(with a floor, see `_scales`) and weighted by 1/sqrt(n) so that every path and
quantity counts equally whatever its sampling. The optimiser is
scipy.optimize.least_squares (trust region reflective, bounds, x_scale). The
uncertainty of each parameter is the square root of the diagonal of
s^2 (J^T J)^-1 at the optimum, s^2 = sum(r^2)/(m - n). Parameters whose
Jacobian column at the start point is ~zero (the data cannot see them) or
lies in a near null space of J (collinear with others) are held at their
start value and reported as not determined; a fitted one that ends ~zero or
collinear at the optimum is reported as not determined with the value it
moved to. The report names the lab test that would determine each.

`extended=True` also fits the extensions of the compiled relation
(docs/theory.md, "Extensions"): phi falling with log(1 + sigma/sigma_ref),
G_gamma0 and G_gammaf as power laws of sigma/sigma_ref, dilatancy on the line
decaying with the sliding, with stress-dilatancy, and the same stress-dilatancy
rule below the line. Default: the paper's relation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from . import features as F
from .data import PathData
from .dataset import Dataset
from .identifiability import (DETERMINED_BY, NO_FRICTION_PATH, bound_warnings, identifiability, jacobian,
                              undetermined_at_start)
from .startvalues import PHI_CAP_DECADES, extension_guess, initial_guess
from .paramtable import TABLE
from .replay import replay
from .solver import DIFF_STEP, FIT_TOL, max_nfev
from .spread import row_weights, weighted
from .fitresult import CONSTANTS, DEFAULT_FREE, EXTENSIONS, TABLE2, CalibrationResult  # noqa: F401  (re-exported)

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

#: phi_c is moved to this fraction of phi (and dphi to this fraction of its
#: cap) when a trial point breaks a coupled rule: strictly inside the rule,
#: with a margin far above rounding
COUPLED_MARGIN = 0.999


def _default_bounds(name: str, v: float) -> tuple:
    """The default search box of `name` started at `v`: the core's table
    (absolute, or v / fit_span .. v x fit_span for a scale)."""
    row = TABLE[name]
    if row["fit_span"] is None:
        return (row["fit_lower"], row["fit_upper"])
    return (v / row["fit_span"], v * row["fit_span"])


def _param(d: dict):
    """Parameters from a trial point, moved inside the coupled rules the box
    bounds cannot express (phi_c < phi; phi(100 sigma_ref) > phi_c)."""
    d = dict(d)
    if d["phi_c_deg"] >= d["phi_deg"]:
        d["phi_c_deg"] = COUPLED_MARGIN * d["phi_deg"]
    dmax = COUPLED_MARGIN * (d["phi_deg"] - d["phi_c_deg"]) / PHI_CAP_DECADES
    if d.get("dphi_deg", 0.0) > dmax:
        d["dphi_deg"] = dmax
    return _core.Parameters(**d)


@dataclass
class FitOptions:
    """How a dataset is fitted (everything of `calibrate` but the data).

    Parameters
    ----------
    start : Parameters or dict, optional
        Start values (default: Table 2 refined by `initial_guess` if `guess`).
    free : list of str or str, optional
        Names to fit (default DEFAULT_FREE, plus CONSTANTS if not
        `fix_constants`, plus EXTENSIONS if `extended`).
    hold : list, dict or str, optional
        Names removed from `free`: a name is held at its start value,
        ``NAME=VALUE`` (or a dict name -> value) at that value (MPa, mm, deg).
    bounds : dict, optional
        name -> (lo, hi).
    weights : dict, optional
        {kind or leg name: factor} on a leg's residuals, on top of the
        leg's own `weight` (index.json).
    fix_constants, extended : bool
        Hold the paper's constants; also fit the extensions.
    tol : float
        Integrator tolerance of the replay.
    max_points : int
        Rows per leg used in the fit (evenly spread in its control variable).
    cnl_outputs : tuple of str
        Quantities fitted on CNL shears ("tau" alone: the friction only).
    guess, multistart : bool
        Start from the data's features; a second start for phi.
    max_nfev : int, optional
        Evaluations per start (default 30 x (free + 1)).
    verbose : int
        scipy's verbosity.
    """

    start: object = None
    free: object = None
    hold: object = None
    bounds: dict | None = None
    weights: dict | None = None
    fix_constants: bool = True
    extended: bool = False
    tol: float = 1e-6
    max_points: int = 60
    cnl_outputs: tuple = ("tau", "u")
    guess: bool = True
    multistart: bool = True
    max_nfev: int | None = None
    verbose: int = 0


def calibrate(cnd=(), ctd=(), cnl=(), cns=(), *, data=None, options=None, **keywords) -> CalibrationResult:
    """Fits the relation's parameters to measured legs of every kind.

    Parameters
    ----------
    cnd, ctd, cnl : list
        Legs per kind: CSV files (contract layout), dicts of arrays,
        (n, 4) arrays or PathData; any may be empty.
    cns : list of (file_or_array, K)
        CNS legs with their normal stiffness K (MPa/mm), or PathData.
    data : Dataset, optional
        The legs as one dataset (each with its kind, K and weight) instead
        of the keywords per kind.
    options : FitOptions, optional
        How to fit; the FitOptions fields may also be given as keywords
        (``free=``, ``hold=``, ``extended=``, ...), which override it.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    ValueError
        No leg, a bad leg (naming it; a `Refusal` for a file), an unknown
        parameter or an invalid held value.
    TypeError
        An unknown option keyword.

    Examples
    --------
    A shear made with G_gamma0 = 5 MPa/mm gives it back (lab data: :doc:`/guides/lab-data`):

    >>> made = ij.Parameters(G_gamma0=5.0)
    >>> r = ij.drive(made, [ij.CTD(sigma=5.0), ij.CND(gamma=1.0)], points=20).leg(1, 20)
    >>> fit = ij.calibrate(cnd=[np.column_stack([r.gamma, r.u, r.tau, r.sigma])], free="G_gamma0", guess=False)
    >>> print(fit.success, f"{fit.parameters.G_gamma0:.4f}", fit.determined)
    True 5.0000 ['G_gamma0']
    >>> ij.calibrate()
    Traceback (most recent call last):
        ...
    ValueError: calibrate: no legs given (cnd=, ctd=, cnl=, cns= or data=)
    """
    import dataclasses

    try:
        opts = dataclasses.replace(options or FitOptions(), **keywords)
    except TypeError as e:
        raise TypeError(f"calibrate: {e}") from None
    if data is None:
        data = Dataset.from_kinds(cnd, ctd, cnl, cns)
    elif any(len(x) if hasattr(x, "__len__") else 1 for x in (cnd, ctd, cnl, cns)):
        raise ValueError("calibrate: give the legs either as data= or as cnd=/ctd=/cnl=/cns=, not both")
    if not len(data):
        raise ValueError("calibrate: no legs given (cnd=, ctd=, cnl=, cns= or data=)")
    return fit_dataset(data, opts)


def reversal_parts(src, kind: str = "CND", stiffness: float = 0.0, name: str | None = None) -> list:
    """A shear-reversal leg (gamma goes back within the leg) as its monotonic
    parts, each a leg `calibrate` accepts.

    The relation has no memory of a turn (docs/reference/shear-reversal.md):
    its state at a row is the row itself (and the sliding on the line, which
    each part takes from the one before it, `PathData.stretches`), so each
    part replayed from its own first row is the leg replayed through the
    turn. This is how the reversal extensions (`reversal_contraction`,
    `reversal_stiffness_ratio`, and the paper's constant
    `dilatancy_unload_ratio`, which only a step back reads) are fitted on a
    CND reversal, e.g. ``calibrate(cnd=[*monotonic, *reversal_parts(f)], extended=True)``,
    as `validate` does. Keep CNL and CNS reversals for validation.

    Parameters
    ----------
    src : str, path-like, (n, 4) array, dict of arrays or PathResult
        The leg (contract layout: gamma, u, tau, sigma in mm and MPa).
    kind : str
        "CND", "CNL" or "CNS".
    stiffness : float
        K of a CNS leg (MPa/mm).
    name : str, optional
        Stem of the parts' names (default: the file name); a part is named
        ``NAME:k`` (k = 0, 1, ...).

    Returns
    -------
    list of PathData
        The parts in order; consecutive parts share the turning row.

    Raises
    ------
    ValueError
        A bad leg (the `load_path` checks of each part, naming it).

    Examples
    --------
    >>> p = ij.Parameters(reversal_contraction=0.7)
    >>> r = ij.drive(p, [ij.CTD(sigma=5.0), ij.CND(gamma=0.6), ij.CND(gamma=0.1)], points=20)
    >>> parts = ij.calibration.reversal_parts(np.column_stack([r.gamma, r.u, r.tau, r.sigma])[20:])
    >>> [(round(float(q.gamma[0]), 2), round(float(q.gamma[-1]), 2)) for q in parts]
    [(0.0, 0.6), (0.6, 0.1)]
    """
    from .data import load_path

    if name is None and isinstance(src, (str, Path)):
        name = str(src)
    name = name or f"<{kind} reversal>"
    # the leg read as validate reads it (its units and signs checked, the turns found as the lab
    # import finds them, noise within a stretch smoothed), then cut at its turns
    return load_path(src, kind, name=name, stiffness=stiffness, reversal=True).stretches()


def fit_dataset(data: Dataset, opts: FitOptions) -> CalibrationResult:
    """The least-squares fit of `data` with `opts` (see `calibrate`).

    Parameters whose Jacobian at the start point is ~zero, or collinear
    with others there, are held at their start value and reported as not
    determined; the friction angle is held without a CNL/CNS shear.

    Parameters
    ----------
    data : Dataset
        The legs, each with its kind, K and weight.
    opts : FitOptions
        How to fit.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    ValueError
        An unknown parameter, an invalid held value or start set, legs
        that determine none of the free parameters.

    Examples
    --------
    >>> fit = fit_dataset(Dataset.from_inputs(["legs"]), FitOptions(hold="N_uf=8"))  # doctest: +SKIP
    """
    from scipy.optimize import least_squares

    paths = data.legs
    fit_paths = [p.subsample(opts.max_points) for p in paths]
    held_at = _resolve_hold(opts.hold)
    free = _resolve_free(opts.free, held_at, opts.fix_constants, opts.extended)
    s0 = _start_values(fit_paths, opts, held_at)
    bnds, lo, hi, x0, xs = _resolve_bounds(free, s0, opts.bounds)
    fun = _Residuals(fit_paths, s0, free, opts.weights, opts.cnl_outputs, opts.tol)
    held, act = _held_at_start(fun, x0, xs, hi)
    for i in held:   # held: its start exactly (x0 was nudged inside the box only for the fit)
        x0[i] = float(np.clip(s0[free[i]], lo[i], hi[i]))

    def fun_act(xa):
        x = x0.copy()
        x[act] = xa
        return fun(x)

    sol = None
    for xa0 in _start_points(fun, act, x0, lo, hi, multistart=opts.multistart):
        s_ = least_squares(fun_act, xa0, bounds=(lo[act], hi[act]), x_scale=xs[act], diff_step=DIFF_STEP,
                           method="trf", xtol=FIT_TOL, ftol=FIT_TOL, gtol=FIT_TOL,
                           max_nfev=opts.max_nfev or max_nfev(len(act)), verbose=opts.verbose)
        if sol is None or s_.cost < sol.cost:
            nfev = s_.nfev + (sol.nfev if sol is not None else 0)
            sol = s_
            sol.nfev = nfev
    xfit = x0.copy()
    xfit[act] = sol.x
    jac = np.zeros((len(sol.fun), len(free)))
    jac[:, act] = sol.jac
    ident = identifiability(jac, xs, xfit, sol.fun, free, held)
    warnings = bound_warnings(free, act, xfit, lo, hi)
    return _result(_param(fun.unpack(xfit)), bool(opts.extended), paths, fun, sol, bnds, ident, warnings)


def _start_values(fit_paths: list, opts: FitOptions, held_at: dict) -> dict:
    """The start set: opts.start, else Table 2 and the guess from the legs
    (the extensions' too if extended), with the held values; refused if not valid."""
    base = dict(TABLE2)
    guess = opts.guess
    if opts.start is not None:
        base.update(opts.start.to_dict() if hasattr(opts.start, "to_dict") else dict(opts.start))
        guess = False
    s0 = initial_guess(fit_paths, base) if guess else dict(base)
    if opts.extended:
        s0 = extension_guess(fit_paths, s0)
    s0.update({k: v for k, v in held_at.items() if v is not None})
    try:
        _core.Parameters(**s0)
    except ValueError as e:
        raise ValueError(f"calibrate: the start values (with --hold) are not a valid set: {e}") from None
    return s0


def _held_at_start(fun: _Residuals, x0, xs, hi) -> tuple:
    """(held: {index: why}, act: the indices fitted) of the free parameters.

    Held at their start value: what the start point's Jacobian cannot see
    (a ~zero column, e.g. G_u_max_plus on a virgin CTD, or one collinear
    with others), and the friction angle without a shear reaching the line."""
    free = fun.free
    J0 = jacobian(fun, x0, xs, hi)
    held = undetermined_at_start(J0, xs, free)
    if not any(p.kind in ("CNL", "CNS") for p in fun.paths):
        held.update({free.index(k): NO_FRICTION_PATH for k in ("phi_deg", "dphi_deg") if k in free})
    act = [i for i in range(len(free)) if i not in held]
    if not act:
        raise ValueError("calibrate: the given legs determine none of the free parameters; add "
                         + "; ".join(f"for {k}: {DETERMINED_BY.get(k, 'a leg that moves it')}" for k in free))
    return held, act


def _start_points(fun: _Residuals, act: list, x0, lo, hi, *, multistart: bool) -> list:
    """The fitted parameters' start points: the given one and, when phi is
    free, one with phi just above the largest mobilised friction of the data
    (every measured state must lie in the Mohr-Coulomb domain; from below,
    the start states of sheared CTD legs are clipped onto a too-low line and
    the fit can stall in a local minimum)."""
    free = fun.free
    starts = [x0[act]]
    if multistart and "phi_deg" in free and free.index("phi_deg") in act:
        ip = act.index(free.index("phi_deg"))
        phim = max((F.phi_m_max_deg(p.tau, p.sigma) for p in fun.paths), default=0.0)
        alt = x0[act].copy()
        alt[ip] = float(np.clip(phim + 1.0, lo[act][ip], hi[act][ip]))
        if abs(alt[ip] - starts[0][ip]) > 0.5:
            starts.append(alt)
    return starts


def _resolve_hold(hold) -> dict:
    """{name: value or None} of `hold`: names (held at their start value),
    "NAME=VALUE" strings (comma separated or a list) or a dict name -> value."""
    if hold is None:
        return {}
    if isinstance(hold, dict):
        items = list(hold.items())
    else:
        parts = [hold] if isinstance(hold, str) else list(hold)
        items = []
        for part in parts:
            for h in str(part).split(","):
                if not h.strip():
                    continue
                name, eq, val = h.partition("=")
                items.append((name.strip(), val.strip() if eq else None))
    out = {}
    for name, val in items:
        if val is None:
            out[name] = None
            continue
        try:
            v = float(val)
        except (TypeError, ValueError):
            raise ValueError(f"calibrate: hold {name}={val!r}: the value must be a number") from None
        if not math.isfinite(v) or isinstance(val, bool):
            raise ValueError(f"calibrate: hold {name}={val!r}: the value must be a finite number")
        out[name] = v
    return out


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
    hold = set(hold)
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
            w = p.weight
            if weights:
                w *= float(weights.get(p.name, weights.get(Path(p.name).name, weights.get(p.kind, 1.0))))
            self.weight[p.name] = w
        self.scales = {p.name: _scales(p) for p in fit_paths}
        self.outputs = {p.name: (tuple(cnl_outputs) if p.kind == "CNL" else p.outputs) for p in fit_paths}
        # an ensemble's mean leg: its rows weighted by the seed spread (spread.row_weights)
        self.row_weights = {p.name: row_weights(p, self.outputs[p.name]) for p in fit_paths}

    def unpack(self, x):
        """The parameter dict of x."""
        d = dict(self.s0)
        d.update({k: float(v) for k, v in zip(self.free, x)})
        return d

    def path(self, p: PathData, pred) -> list:
        r = residuals(p, pred, self.scales[p.name], self.outputs[p.name], self.weight[p.name])
        return r if pred is None else weighted(r, self.row_weights[p.name])   # PENALTY unweighted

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


def _result(fitted, extended, paths, fun, sol, bnds, ident, warnings) -> CalibrationResult:
    """The CalibrationResult: residuals per path with the fitted parameters."""
    fit_paths, free, s0 = fun.paths, fun.free, fun.s0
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
    phi_m = {p.name: F.phi_m_max_deg(p.tau, p.sigma) for p in paths if p.kind in ("CNL", "CNS")}
    return CalibrationResult(
        parameters=fitted, uncertainty=ident["uncertainty"], residuals=resid, residuals_by_quantity=resid_q,
        determined=ident["determined"], undetermined=ident["undetermined"], weak=ident["weak"],
        diagnosis=ident["diagnosis"], free=free, start={k: float(s0[k]) for k in s0}, bounds=bnds, extended=extended,
        phi_m_cnl=phi_m,
        paths=[{"name": p.name, "kind": p.kind, "rows": len(p), "rows_fitted": len(q), "K": p.stiffness,
                "weight": fun.weight[q.name]}
               for p, q in zip(paths, fit_paths)],
        success=bool(sol.success), message=str(sol.message), nfev=int(sol.nfev), cost=float(sol.cost),
        correlation=ident["correlation"], held=ident["held"], warnings=warnings)
