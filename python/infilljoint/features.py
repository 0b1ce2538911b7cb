"""Features read off measured paths, as the paper reads its curves, and the
paper's DEM figures they are compared with: each computed here once.
Pure numpy (no compiled core): the DEM tools use it too."""
from __future__ import annotations

import math

import numpy as np

#: the paper's DEM (Figure 5 caption, Table 2, sections 3.3, 5.1)
PAPER_DEM = {
    "ctd_u_mm": (0.07, 0.21, 0.35, 0.58),
    "ctd_sigma_MPa": (1.0, 5.0, 10.0, 20.0),
    "phi_deg": 29.0,
    "phi_c_deg": 12.0,
    "N_gamma0": 2.4,
    "G_gamma0": 3.8,
}

#: how close a DEM must come to PAPER_DEM (issue 9): stress factors on the
#: virgin CTD (the first point, 1 MPa at 0.07 mm, is the least resolved),
#: angle bands (deg), a factor on the CND slopes; servo and rest-phase limits
PAPER_DEM_TOLERANCE = {
    "ctd_factor_first": 2.5,
    "ctd_factor": 1.35,
    "phi_deg": 3.0,
    "phi_c_deg": 4.0,
    "slope_factor": 2.0,
    "servo_rms": 0.01,
    "rest_relaxation": 0.05,
}

PAPER_VIRGIN_CTD = ((0.0, 0.0),) + tuple(zip(PAPER_DEM["ctd_sigma_MPa"], PAPER_DEM["ctd_u_mm"]))
"""(sigma MPa, u mm) of the paper's DEM virgin CTD (caption of its Figure 5)."""

# |tau0| <= this x sigma: a state not sheared yet. A DEM sample closed along its
# virgin CTD keeps a small residual tau (data/dem: 1.4-2.5 % of sigma at 1-20 MPa);
# a sheared state carries tan(phi_c) sigma ~ 0.2 sigma or more
UNSHEARED_TAU = 0.05
VIRGIN_SIGMA0 = 0.05    # sigma0 <= this x the path's largest sigma: a virgin CTD starts near zero
FRICTION_SIGMA_FLOOR = 0.05  # rows below this x the path's largest sigma are noise for tau/sigma


def paper_u_at(sig_MPa):
    """u (mm) of the paper's DEM virgin CTD at sigma (MPa), interpolated."""
    s, u = zip(*PAPER_VIRGIN_CTD)
    return float(np.interp(sig_MPa, s, u))


def mobilised_friction(tau, sigma) -> np.ndarray:
    """|tau|/sigma on the rows with sigma above FRICTION_SIGMA_FLOOR x its largest value."""
    tau, sigma = np.asarray(tau, float), np.asarray(sigma, float)
    m = sigma > FRICTION_SIGMA_FLOOR * max(float(sigma.max()), 1e-12)
    return np.abs(tau[m]) / sigma[m]


def phi_m_max_deg(tau, sigma) -> float:
    """Largest mobilised friction angle atan(|tau|/sigma) of a path (deg); 0 without rows."""
    x = mobilised_friction(tau, sigma)
    return float(np.degrees(np.arctan(x.max()))) if x.size else 0.0


def is_unsheared(tau0: float, sigma0: float) -> bool:
    """A start state with no shear stress yet (up to UNSHEARED_TAU x sigma)."""
    return abs(tau0) <= UNSHEARED_TAU * max(abs(sigma0), 1e-12) + 1e-9


def is_virgin_ctd_loading(p) -> bool:
    """A CTD loading from the virgin state: closing, unsheared, from sigma near zero."""
    smax = float(np.max(p.sigma))
    return (p.kind == "CTD" and p.u[-1] > p.u[0] and is_unsheared(p.tau[0], smax)
            and p.sigma[0] <= VIRGIN_SIGMA0 * smax)


def virgin_ctd_sigma(N_u0: float, sigma_ref: float, u):
    """sigma on the virgin CTD of the relation (normal exponent 1/3): the
    closed form of dsigma/du = N_u0 (sigma/sigma_ref)^(1/3)."""
    return (2.0 * N_u0 * np.asarray(u, float) / (3.0 * sigma_ref ** (1.0 / 3.0))) ** 1.5


def virgin_ctd_N_u0(sigma, du, sigma_ref: float):
    """N_u0 that puts the state (du, sigma) on the relation's virgin CTD (inverse of virgin_ctd_sigma)."""
    return 1.5 * sigma_ref ** (1.0 / 3.0) * np.asarray(sigma, float) ** (2.0 / 3.0) / np.asarray(du, float)


def cnd_features(gamma, tau, sigma) -> dict | None:
    """The paper's reading of a CND shear (section 3.2): the contractant part
    ends at the minimum of sigma (the contractant-dilatant transition);
    N_gamma0 = -dsigma/dgamma and G_gamma0 = dtau/dgamma over it, phi_c the
    mobilised friction angle there. None if the path does not shear forward
    from sigma > 0; contractant False if sigma falls at no row."""
    gamma, tau, sigma = (np.asarray(a, float) for a in (gamma, tau, sigma))
    if not (gamma[-1] > gamma[0] and sigma[0] > 0):
        return None
    dg = gamma - gamma[0]
    i = int(np.argmin(sigma))
    if i < 2 or dg[i] <= 0:
        return {"contractant": False}
    k = max(3, int(np.searchsorted(dg, 0.25 * dg[i])))
    k = min(k, i + 1)
    G0 = float(np.polyfit(dg[:k], tau[:k] - tau[0], 1)[0])
    return {"contractant": True,
            "N_gamma0": float(-(sigma[i] - sigma[0]) / dg[i]),
            "G_gamma0": G0,
            "phi_c_deg": float(math.degrees(math.atan(tau[i] / max(sigma[i], 1e-12)))),
            "gamma_transition": float(dg[i]), "tau_transition": float(tau[i]),
            "sigma_transition": float(sigma[i])}


def peak_ratio(tau) -> float:
    """max tau / tau at the end, on a running mean over 5% of the rows (1 = no peak)."""
    tau = np.asarray(tau, float)
    w = max(1, len(tau) // 20)
    sm = np.convolve(tau, np.ones(w) / w, mode="valid")
    return float(np.max(sm) / sm[-1]) if sm[-1] > 0 else float("nan")
