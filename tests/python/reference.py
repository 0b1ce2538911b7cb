"""Independent Python implementations of the relation, written from
shared/notes/relation.md (not from the C++ core), for the tests.

Everything is in the paper's units (MPa, mm) unless parameters say otherwise.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def consts(p):
    return dict(
        Ng0=p.N_gamma0, Ngd=p.N_gamma_dil, Gg0=p.G_gamma0, Ggf=p.G_gammaf,
        Nu0=p.N_u0, Nuf=p.N_uf, sref=p.sigma_ref, Gup=p.G_u_max_plus, Gum=p.G_u_max_minus,
        t=math.tan(math.radians(p.phi_deg)), tc=math.tan(math.radians(p.phi_c_deg)),
        r_dil=p.dilatancy_unload_ratio, r_u=p.normal_unload_ratio, base=p.stiffness_decay_base,
        n=p.normal_exponent,
    )


def f_of(c, x):
    """f(x) = (1 - exp(-x/t)) / (1 - exp(-1))."""
    return (1.0 - math.exp(-x / c["t"])) / (1.0 - math.exp(-1.0))


def N_of(c, x):
    """Eq. 24 with the power of 20: N(0) = N_u0, N(t) = N_uf."""
    b = c["base"]
    return (b * c["Nu0"] - c["Nuf"]) / (b - 1) - (c["Nu0"] - c["Nuf"]) / (b - 1) * b ** (x / c["t"])


def oriented_moduli(c, x, sigma, on_line=None):
    """P+ and P- (eqs. 22-24) at ratio x = |tau|/sigma >= 0, oriented frame.
    Rows [G_gamma, G_u], [N_gamma, N_u]."""
    t, tc = c["t"], c["tc"]
    if on_line is None:
        on_line = x >= t
    f = f_of(c, x)
    if on_line:
        Ngp, Ggp = 0.0, 0.0
    elif x < tc:
        Ngp, Ggp = -c["Ng0"], c["Gg0"] - (c["Gg0"] - c["Ggf"]) * f
    else:
        Ngp, Ggp = c["Ngd"], c["Gg0"] - (c["Gg0"] - c["Ggf"]) * f
    Ngm = -c["Ng0"] if x < tc else c["r_dil"] * c["Ngd"]
    Ggm = c["Gg0"]
    Nup = N_of(c, x) * (sigma / c["sref"]) ** c["n"] if sigma > 0 else 0.0
    Num = c["r_u"] * Nup
    Gup, Gum = c["Gup"] * f, c["Gum"] * f
    Pp = np.array([[Ggp, Gup], [Ngp, Nup]])
    Pm = np.array([[Ggm, Gum], [Ngm, Num]])
    return Pp, Pm


def eq13(Pp, Pm, dg, du):
    """(dtau, dsigma) = 1/2 (P+ + P-) d + 1/(2|d|) (P+ - P-) (dg^2, du^2)."""
    n = math.hypot(dg, du)
    if n == 0.0:
        return np.zeros(2)
    d = np.array([dg, du])
    d2 = np.array([dg * dg, du * du]) / n
    return 0.5 * (Pp + Pm) @ d + 0.5 * (Pp - Pm) @ d2


def physical_moduli(c, tau, sigma):
    """Physical P+, P- at (tau, sigma): for tau < 0 the mirror image."""
    x = abs(tau) / sigma if sigma > 0 else 0.0
    x = min(x, c["t"])
    Pp, Pm = oriented_moduli(c, x, sigma)
    if tau >= 0:
        return Pp, Pm
    # dtau = o F_tau(o dg, du), dsigma = F_sigma(o dg, du) with o = -1:
    # dgamma > 0 is unloading; the off-diagonal (tau-sigma) couplings flip sign.
    Qp = np.array([[Pm[0, 0], -Pp[0, 1]], [-Pm[1, 0], Pp[1, 1]]])
    Qm = np.array([[Pp[0, 0], -Pm[0, 1]], [-Pp[1, 0], Pm[1, 1]]])
    return Qp, Qm


def increment(c, tau, sigma, dg, du):
    """Eq. 13 once at (tau, sigma), with mirror symmetry for tau < 0 (and the
    orientation of dgamma at tau = 0)."""
    o = 1.0 if tau > 0 or (tau == 0 and dg >= 0) else -1.0
    x = min(abs(tau) / sigma, c["t"]) if sigma > 0 else 0.0
    Pp, Pm = oriented_moduli(c, x, sigma)
    r = eq13(Pp, Pm, o * dg, du)
    return np.array([o * r[0], r[1]])


# --- a fixed-step RK4 reference for the shear paths ----------------------
#
# Oriented frame, tau >= 0, forward shear dgamma = +1 per unit gamma. The
# right-hand side switches at x = tan(phi_c) (and at the line); the reference
# lands a step exactly on each switch (the crossing fraction of the last
# step is solved with brentq on the smooth RK4 step of the current zone), so
# no fixed step straddles a switch.

def _rate(c, zone, tau, sigma, K):
    """(dtau, dsigma, du) per unit gamma, zone forced; K: None = CND (du = 0),
    else the CNS stiffness (dsigma + K du = 0; K = 0 is CNL)."""
    x = tau / sigma
    Pp, Pm = oriented_moduli(c, x, sigma, on_line=(zone == "line"))
    if zone == "contractant":
        Pp[1, 0] = Pm[1, 0] = -c["Ng0"]
    elif zone == "dilatant":
        Pp[1, 0], Pm[1, 0] = c["Ngd"], c["r_dil"] * c["Ngd"]
    if K is None:
        du = 0.0
    else:
        # the sigma row of eq. 13 for d = (1, du), in scalars (brentq calls it often)
        a0, a1 = Pp[1, 0] + Pm[1, 0], Pp[1, 1] + Pm[1, 1]
        b0, b1 = Pp[1, 0] - Pm[1, 0], Pp[1, 1] - Pm[1, 1]

        def cond(du):
            n = math.sqrt(1.0 + du * du)
            return 0.5 * (a0 + a1 * du) + 0.5 * (b0 + b1 * du * du) / n + K * du
        a, b = -1.0, 1.0
        while cond(a) * cond(b) > 0:
            a, b = 2 * a, 2 * b
        du = brentq(cond, a, b, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200)
    r = eq13(Pp, Pm, 1.0, du)
    if zone == "line":
        r[0] = c["t"] * r[1]
    return np.array([r[0], r[1], du])


def _rk4(c, zone, z, h, K):
    f = lambda y: _rate(c, zone, y[0], y[1], K)  # noqa: E731
    k1 = f(z)
    k2 = f(z + 0.5 * h * k1)
    k3 = f(z + 0.5 * h * k2)
    k4 = f(z + h * k3)
    return z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def reference_shear(p, tau0, sigma0, gamma_total, h, K=None):
    """Forward shear from (tau0 >= 0, sigma0 > 0) over gamma_total with RK4
    of step h; returns (tau, sigma, u - u0) at the end. Handles the switch
    contractant -> dilatant and dilatant -> line by landing on it."""
    c = consts(p)
    z = np.array([tau0, sigma0, 0.0])
    x0 = tau0 / sigma0
    zone = "contractant" if x0 < c["tc"] else ("dilatant" if x0 < c["t"] else "line")
    g = 0.0
    nxt = {"contractant": ("dilatant", c["tc"]), "dilatant": ("line", c["t"])}
    while g < gamma_total * (1 - 1e-15):
        hh = min(h, gamma_total - g)
        z1 = _rk4(c, zone, z, hh, K)
        if zone in nxt:
            new, k = nxt[zone]
            if z1[0] - k * z1[1] >= 0.0:  # crossed the switch inside this step
                def past_switch(th, k=k, zone=zone, z=z, hh=hh):  # > 0 beyond the switch tau = k sigma
                    y = _rk4(c, zone, z, th * hh, K)
                    return y[0] - k * y[1]

                frac = brentq(past_switch, 0.0, 1.0, xtol=1e-15)
                z = _rk4(c, zone, z, frac * hh, K)
                z[0] = k * z[1]
                g += frac * hh
                zone = new
                continue
        z = z1
        g += hh
    return z
