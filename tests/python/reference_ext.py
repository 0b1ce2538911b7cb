"""Independent Python integration of the extended relation (docs/theory.md,
"Extensions"), written from the equations, not from the C++ core: forward
shear under CNS control (K = 0: CNL) with scipy's solve_ivp, the zone
switches x = tan(phi_c) and the line as events, the state (tau, sigma, u,
slide)."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


def law(p, sigma, slide):
    """t, G0, Gf, N_line, L_sigma, L_slide of the extended law."""
    s = max(sigma, 0.0)
    y = s / p.sigma_ref
    cap = y >= 100.0
    phi = math.radians(p.phi_deg - p.dphi_deg * math.log10(1.0 + min(y, 100.0)))
    tphi = math.tan(phi)
    dtphi = 0.0 if cap else -(1 + tphi ** 2) * math.radians(p.dphi_deg) / (math.log(10) * (p.sigma_ref + s))
    d = p.line_dilatancy * math.exp(-slide / p.dilatancy_slide)
    t = tphi + p.stress_dilatancy * d
    yg = max(y, 1e-3)
    G0 = p.G_gamma0 * yg ** p.G_gamma0_exponent
    Gf = p.G_gammaf * yg ** p.G_gammaf_exponent
    k = y ** p.normal_exponent if s > 0 else 0.0
    N_line = d * p.normal_unload_ratio * p.N_uf * k
    return dict(t=t, G0=G0, Gf=Gf, N_line=N_line, L_sigma=t + s * dtphi, L_slide=-s * p.stress_dilatancy * d / p.dilatancy_slide, k=k,
                t_cs=tphi)


def moduli(p, zone, tau, sigma, slide):
    L = law(p, sigma, slide)
    t = L["t"]
    x = min(tau / sigma, t)
    f = (1 - math.exp(-x / t)) / (1 - math.exp(-1))
    b = p.stiffness_decay_base
    N = (b * p.N_u0 - p.N_uf) / (b - 1) - (p.N_u0 - p.N_uf) / (b - 1) * b ** (x / t)
    Nup = N * L["k"]
    if zone == "line":
        Ggp, Ngp, Ngm = L["L_sigma"] * L["N_line"] + L["L_slide"], L["N_line"], p.dilatancy_unload_ratio * p.N_gamma_dil
    elif zone == "dilatant":
        Ggp, Ngp, Ngm = L["G0"] - (L["G0"] - L["Gf"]) * f, p.N_gamma_dil, p.dilatancy_unload_ratio * p.N_gamma_dil
    else:
        Ggp, Ngp, Ngm = L["G0"] - (L["G0"] - L["Gf"]) * f, -p.N_gamma0, -p.N_gamma0
    Pp = np.array([[Ggp, p.G_u_max_plus * f], [Ngp, Nup]])
    Pm = np.array([[L["G0"], p.G_u_max_minus * f], [Ngm, p.normal_unload_ratio * Nup]])
    return Pp, Pm, L


def eq13(Pp, Pm, dg, du):
    n = math.hypot(dg, du)
    d = np.array([dg, du])
    return 0.5 * (Pp + Pm) @ d + 0.5 * (Pp - Pm) @ (d * d / n)


def rate(p, zone, z, K):
    """(dtau, dsigma, du, dslide) per unit forward shear; du solves dsigma + K du = 0.
    Below the line eq. 13 takes the elastic part du + D of du, D the plastic
    dilatancy b max(0, x - tan phi(sigma)) / beta (dilatancy_below_line)."""
    tau, sigma, _u, slide = z
    Pp, Pm, L = moduli(p, zone, tau, sigma, slide)
    D = 0.0
    if zone != "line" and p.dilatancy_below_line > 0:
        D = p.dilatancy_below_line * max(0.0, min(tau / sigma, L["t"]) - L["t_cs"]) / p.stress_dilatancy
    cond = lambda du: eq13(Pp, Pm, 1.0, du + D)[1] + K * du  # noqa: E731
    a, b = -1.0, 1.0
    while cond(a) * cond(b) > 0:
        a, b = 2 * a, 2 * b
    du = brentq(cond, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    r = eq13(Pp, Pm, 1.0, du + D)
    if zone == "line":
        return [L["L_sigma"] * r[1] + L["L_slide"], r[1], du, 1.0]
    return [r[0], r[1], du, 0.0]


def shear(p, tau0, sigma0, gamma, K=0.0, rtol=1e-11):
    """Forward shear over `gamma` from (tau0, sigma0), slide 0, under CNS
    stiffness K (0: CNL). Returns the end state (tau, sigma, u - u0, slide)
    and the gamma at which the line was reached (None if not)."""
    tc = math.tan(math.radians(p.phi_c_deg))
    z = np.array([tau0, sigma0, 0.0, 0.0])
    zone = "contractant" if tau0 / sigma0 < tc else "dilatant"
    g, g_line = 0.0, None
    while g < gamma * (1 - 1e-14):
        if zone == "line":  # stays on it in forward shear (plastic sliding)
            sol = solve_ivp(lambda _s, y, zn=zone: rate(p, zn, y, K), (g, gamma), z, rtol=rtol, atol=1e-13,
                            method="DOP853")
            return sol.y[:, -1], g_line
        def ev_tc(_s, y):
            return y[0] - tc * y[1]

        def ev_line(_s, y):
            return y[0] - law(p, y[1], y[3])["t"] * y[1]

        ev_tc.terminal = ev_line.terminal = True
        ev_tc.direction = ev_line.direction = 1
        events = [ev_tc] if zone == "contractant" else [ev_line]
        sol = solve_ivp(lambda _s, y, zn=zone: rate(p, zn, y, K), (g, gamma), z, rtol=rtol, atol=1e-13,
                        method="DOP853", events=events)
        z, g = sol.y[:, -1], sol.t[-1]
        if sol.status == 1:
            if zone == "contractant":
                z[0], zone = tc * z[1], "dilatant"
            else:
                z[0], zone, g_line = law(p, z[1], z[3])["t"] * z[1], "line", g
    return z, g_line
