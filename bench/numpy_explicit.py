"""The explicit batch update of explicit.hpp written as plain vectorized NumPy
(the baseline the C++ kernel is compared with): one evaluation of eq. 13 per
contact, with error control the Heun end-point evaluation and its estimate,
the same domain and switch checks; contacts that fail are only flagged (the
C++ path would hand them to the scalar step)."""
import math

import numpy as np


def constants(p=None):
    """Table 2 defaults (MPa, mm)."""
    d = dict(N_gamma0=2.4, N_gamma_dil=3.4, G_gamma0=3.8, G_gammaf=1.2, N_u0=20.0, N_uf=8.0, sigma_ref=1.0,
             G_u_max_plus=3.7, G_u_max_minus=17.5, phi_deg=29.0, phi_c_deg=12.0, dilatancy_unload_ratio=3.5,
             normal_unload_ratio=2.7, stiffness_decay_base=20.0, normal_exponent=1.0 / 3.0)
    if p:
        d.update(p)
    d["t"] = math.tan(math.radians(d["phi_deg"]))
    d["tc"] = math.tan(math.radians(d["phi_c_deg"]))
    return d


def _eval(c, x, sigma, dil, wpg, wmg, wpu, wmu):
    t = c["t"]
    b = c["stiffness_decay_base"]
    f = (1.0 - np.exp(-x / t)) / (1.0 - math.exp(-1.0))
    Nx = (b * c["N_u0"] - c["N_uf"]) / (b - 1) - (c["N_u0"] - c["N_uf"]) / (b - 1) * np.power(b, x / t)
    k = np.power(sigma / c["sigma_ref"], c["normal_exponent"])
    Gp = c["G_gamma0"] - (c["G_gamma0"] - c["G_gammaf"]) * f
    Ngp = np.where(dil, c["N_gamma_dil"], -c["N_gamma0"])
    Ngm = np.where(dil, c["dilatancy_unload_ratio"] * c["N_gamma_dil"], -c["N_gamma0"])
    Nup = Nx * k
    dtau = Gp * wpg + c["G_gamma0"] * wmg + c["G_u_max_plus"] * f * wpu + c["G_u_max_minus"] * f * wmu
    dsig = Ngp * wpg + Ngm * wmg + Nup * wpu + c["normal_unload_ratio"] * Nup * wmu
    return dtau, dsig, k


def step(c, tau, sigma, u, gamma, dgamma, du, tol, error_estimate=True):  # noqa: PLR0913, PLR0917  (the kernel's arrays)
    """Updates the arrays in place; returns the mask of contacts left over."""
    t, tc = c["t"], c["tc"]
    o = np.where(np.where(tau != 0.0, tau, dgamma) < 0.0, -1.0, 1.0)
    tp, g = o * tau, o * dgamma
    n = np.hypot(g, du)
    zero = n == 0.0
    inv_n = 1.0 / np.where(zero, 1.0, n)
    g2, u2 = g * g * inv_n, du * du * inv_n
    wpg, wmg, wpu, wmu = 0.5 * (g + g2), 0.5 * (g - g2), 0.5 * (du + u2), 0.5 * (du - u2)
    ok = (sigma > 0.0) & (tp >= 0.0)
    s_safe = np.where(ok, sigma, 1.0)
    x0 = np.minimum(tp / s_safe, t)
    ok &= tp / s_safe < t
    dil = x0 >= tc
    dt0, ds0, k0 = _eval(c, x0, s_safe, dil, wpg, wmg, wpu, wmu)
    tp1, s1 = tp + dt0, sigma + ds0
    ok &= (s1 > 0.0) & (tp1 >= 0.0) & (tp1 < t * s1) & ((tp1 >= tc * s1) == dil)
    tpn, sn = tp1, s1
    if error_estimate:
        s1s = np.where(s1 > 0.0, s1, 1.0)
        x1 = np.clip(tp1 / s1s, 0.0, t)
        dt1, ds1, k1 = _eval(c, x1, s1s, dil, wpg, wmg, wpu, wmu)
        tpn = tp + 0.5 * (dt0 + dt1)
        sn = sigma + 0.5 * (ds0 + ds1)
        floor = tol * c["sigma_ref"] * np.minimum(1.0, np.maximum(k0, k1))
        ok &= np.abs(0.5 * (dt1 - dt0)) <= floor + tol * np.maximum(tp, np.abs(tpn))
        ok &= np.abs(0.5 * (ds1 - ds0)) <= floor + tol * np.maximum(sigma, np.abs(sn))
        ok &= (sn > 0.0) & (tpn >= 0.0) & (tpn < t * sn) & ((tpn >= tc * sn) == dil)
    ok &= np.isfinite(tpn) & np.isfinite(sn)
    np.copyto(tau, o * tpn, where=ok)
    np.copyto(sigma, sn, where=ok)
    u += np.where(ok, du, 0.0)
    gamma += np.where(ok, dgamma, 0.0)
    return ~(ok | zero)
