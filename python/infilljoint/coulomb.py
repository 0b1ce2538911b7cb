"""The Coulomb-slip joint, the baseline a 3DEC user would pick, replayed on
the same paths and fitted by the same least squares as the relation (for the
side-by-side validation; it is not part of the compiled relation).

Elastic - perfectly plastic, no cohesion, no tension:

    normal stiffness  k_n(sigma) = kn0 (sigma / sigma_ref)^en    (u > 0 closure)
    shear stiffness   k_s constant
    limit             |tau| <= sigma tan(phi)
    on the limit      plastic shear slip dg_p dilates: du_p = -tan(psi) |dg_p|

so that d sigma = k_n (du - du_p) and d tau = k_s (dgamma - dg_p). The
normal elastic part is integrated exactly for the power law,
sigma^(1-en) linear in u (regular at sigma = 0 like the relation's virgin
CTD); each data row is split into `SUBSTEPS` substeps with the plastic
correction solved in closed form for the control of the path (CTD: du
given; CND: du = 0; CNL/CNS: sigma = sigma0 - K (u - u0))."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .data import PathData
from .replay import TAU0_NOISE
from .solver import DIFF_STEP, FIT_TOL, max_nfev

SUBSTEPS = 20
NAMES = ("kn0", "en", "ks", "phi_deg", "psi_deg")


@dataclass
class CoulombSlip:
    kn0: float = 20.0      # normal stiffness at sigma_ref (stress/length)
    en: float = 1.0 / 3.0  # exponent of sigma/sigma_ref in k_n
    ks: float = 5.0        # shear stiffness (stress/length)
    phi_deg: float = 35.0  # friction angle
    psi_deg: float = 10.0  # dilation angle on the limit
    sigma_ref: float = 1.0

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in NAMES + ("sigma_ref",)}


def _normal(c: CoulombSlip, sigma: float, du_e: float) -> float:
    """sigma after an elastic normal displacement du_e: exact for the power law."""
    a = 1.0 - c.en
    s = max(sigma, 0.0) ** a + a * c.kn0 * c.sigma_ref ** (-c.en) * du_e
    return s ** (1.0 / a) if s > 0.0 else 0.0


def _kn(c: CoulombSlip, sigma: float) -> float:
    return c.kn0 * (max(sigma, 1e-3 * c.sigma_ref) / c.sigma_ref) ** c.en


def replay_coulomb(c: CoulombSlip, path: PathData) -> dict:
    """Response of the Coulomb-slip joint along `path` at its rows (dict of
    arrays gamma, u, tau, sigma), started from the first row like replay()."""
    tp, tpsi = math.tan(math.radians(c.phi_deg)), math.tan(math.radians(c.psi_deg))
    sigma = max(float(path.sigma[0]), 0.0)
    tau = float(path.tau[0])
    if abs(tau) <= TAU0_NOISE * max(float(np.max(np.abs(path.sigma))), 1e-300):
        tau = 0.0
    tau = min(max(tau, -tp * sigma), tp * sigma)
    u, gamma = float(path.u[0]), float(path.gamma[0])
    sigma0, u0, K = sigma, u, path.stiffness
    out = {"gamma": [gamma], "u": [u], "tau": [tau], "sigma": [sigma]}
    kind = path.kind
    for i in range(1, len(path.gamma)):
        if kind == "CTD":
            du_row, dg_row = (float(path.u[i]) - u) / SUBSTEPS, 0.0
        else:
            du_row, dg_row = 0.0, (float(path.gamma[i]) - gamma) / SUBSTEPS
        for _ in range(SUBSTEPS):
            if kind == "CTD":
                sigma = _normal(c, sigma, du_row)
                u += du_row
                lim = tp * sigma
                tau = min(max(tau, -lim), lim)  # the limit follows sigma down
                continue
            gamma += dg_row
            t_tr = tau + c.ks * dg_row
            lim = tp * sigma
            if abs(t_tr) <= lim:
                tau = t_tr
                continue
            # plastic: the dilation raises sigma by k_eff tan(psi) dg_p
            kn = _kn(c, sigma)
            if kind == "CND":
                k_eff, share = kn, 0.0
            else:  # CNL (K = 0) / CNS: the spring takes K/(kn+K) of it
                k_eff, share = K * kn / (kn + K), kn / (kn + K)
            dgp = (abs(t_tr) - lim) / (c.ks + tp * k_eff * tpsi)
            sigma += k_eff * tpsi * dgp
            tau = math.copysign(tp * sigma, t_tr)
            u -= share * tpsi * dgp  # u > 0 closure: dilation lowers u
        if kind in ("CNL", "CNS"):
            sigma = max(sigma0 - K * (u - u0), 0.0)
        out["gamma"].append(gamma)
        out["u"].append(u)
        out["tau"].append(tau)
        out["sigma"].append(sigma)
    return {k: np.asarray(v) for k, v in out.items()}


def initial_coulomb(paths, sigma_ref: float = 1.0) -> CoulombSlip:
    """Start values: the CNL shears' largest friction, the initial CND slope,
    a dilation angle from the end of the CNL shears, k_n from the virgin CTD."""
    from . import features as F

    c = CoulombSlip(sigma_ref=sigma_ref)
    cnl = [p for p in paths if p.kind == "CNL" and p.sigma[0] > 0]
    if cnl:
        c.phi_deg = float(np.mean([F.phi_m_max_deg(p.tau, p.sigma) for p in cnl]))
        rates = [-np.polyfit(p.gamma[-len(p.gamma) // 4:], p.u[-len(p.u) // 4:], 1)[0] for p in cnl]
        c.psi_deg = float(np.clip(math.degrees(math.atan(max(np.mean(rates), 0.01))), 0.5, 40.0))
    feats = [f for f in (F.cnd_features(p.gamma, p.tau, p.sigma) for p in paths if p.kind == "CND")
             if f and f.get("G_gamma0", 0) > 0]
    if feats:
        c.ks = float(np.median([f["G_gamma0"] for f in feats]))
    return c


def fit_coulomb(paths, *, max_points: int = 60, cnl_outputs=("tau", "u"), sigma_ref: float = 1.0):
    """Least squares of the Coulomb-slip joint on `paths` (PathData), with
    the residuals, scales, weights and optimizer settings of calibrate().
    Returns (CoulombSlip, {path name: normalised RMS per quantity})."""
    from scipy.optimize import least_squares

    from .calibration import _scales, residuals
    from .spread import row_weights, weighted

    fit_paths = [p.subsample(max_points) for p in paths]
    c0 = initial_coulomb(fit_paths, sigma_ref)
    outs = {p.name: (tuple(cnl_outputs) if p.kind == "CNL" else p.outputs) for p in fit_paths}
    scales = {p.name: _scales(p) for p in fit_paths}
    wts = {p.name: row_weights(p, outs[p.name]) for p in fit_paths}   # an ensemble's seed spread
    lo = np.array([c0.kn0 / 30, 0.0, c0.ks / 30, 5.0, 0.0])
    hi = np.array([c0.kn0 * 30, 0.95, c0.ks * 30, 60.0, 45.0])
    x0 = np.clip(np.array([getattr(c0, k) for k in NAMES]), lo + 1e-6, hi - 1e-6)

    def make(x):
        return CoulombSlip(*map(float, x), sigma_ref=sigma_ref)

    def fun(x):
        c = make(x)
        return np.concatenate([r for p in fit_paths for r in
                               weighted(residuals(p, replay_coulomb(c, p), scales[p.name], outs[p.name]),
                                        wts[p.name])])

    sol = least_squares(fun, x0, bounds=(lo, hi), x_scale=np.maximum(np.abs(x0), 1e-2), diff_step=DIFF_STEP,
                        method="trf", xtol=FIT_TOL, ftol=FIT_TOL, gtol=FIT_TOL, max_nfev=max_nfev(len(NAMES)))
    c = make(sol.x)
    return c, {p.name: _rms(p, replay_coulomb(c, p), scales[p.name]) for p in fit_paths}


def _rms(path, pred, scale) -> dict:
    return {q: float(np.sqrt(np.mean(((np.asarray(pred[q])[1:] - getattr(path, q)[1:]) / scale[q]) ** 2)))
            for q in path.outputs}
