"""Start values of a calibration read off the data, in the spirit of the
paper's reading of its curves (section 4.1): the friction angle from the
mobilised friction of the shears, N_u0 from the virgin normal loading, the
CND slopes; and start values for the extensions."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from . import _core
from . import features as F
from .data import PathData

#: decades of phi's log law, log10(1 + phi_sigma_cap): the core's, so that
#: a start value kept under it passes the core's rule on dphi_deg
PHI_CAP_DECADES = _core.phi_cap_decades


def initial_guess(paths: Sequence[PathData], base: dict) -> dict:
    """Start values from the data, in the spirit of the paper's reading of
    the curves: phi from the largest mobilised friction of the CNL shears,
    N_u0 from the closed form of the virgin CTD loading, N_gamma0 / G_gamma0
    from the initial CND slopes, phi_c from tau/sigma at the minimum of sigma
    on CND. Anything the data do not show stays at `base` (Table 2)."""
    g = dict(base)
    cnl = [p for p in paths if p.kind in ("CNL", "CNS") and p.sigma[0] > 0 and p.gamma[-1] > p.gamma[0]]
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
    start > 0: at d0 = 0 the others are invisible), and the reversal
    contraction of the DEM's reversals, 1 (only a step back reads it:
    without a reversal leg it stays there, undetermined)."""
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
    # reversal_contraction (0) and reversal_stiffness_ratio (1) start off: only a leg that steps back
    # reads them, and an extension the data cannot determine stays off rather than on at an arbitrary start
    return g
