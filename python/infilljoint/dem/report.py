"""Checks of a DEM run: quasi-static measures (servo tracking, rest, inertial
numbers, rate halving, friction angles), the length scale from the virgin
CTD, and the short printed summary."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..features import cnd_features, paper_u_at, phi_m_max_deg
from .collect import read_raw
from .plan import sig_tag


def rest_report(work: Path):
    """Change of tau and sigma while the plate is held after each shear leg.

    With the rest samples (`rest_*.txt`, written by dem/leg_shear.in) the
    change is read on block means, as the leg's rows are: from the leg's last
    row before the stop to the last block of the rest (`dtau_over_sigma`,
    `dsigma_over_sigma`), and over the second half of the rest
    (`*_second_half`: the stresses should have stopped evolving there); the
    instantaneous values at the two ends (screen lines REST0, REST1) are kept
    as `*_instant`. Without rest samples (runs before them) the instantaneous
    change is the only one."""
    out = {}
    pat0 = re.compile(r"^REST0 (\S+) tau=(\S+) sig=(\S+)$", re.M)
    pat1 = re.compile(r"^REST1 (\S+) tau=(\S+) sig=(\S+)$", re.M)
    for scr in sorted(work.glob("br_*.screen")):
        text = scr.read_text(errors="replace")
        before = {m[0]: (float(m[1]), float(m[2])) for m in pat0.findall(text)}
        for name, t1_text, s1_text in pat1.findall(text):
            if name not in before:
                continue
            t0, s0 = before[name]
            t1, s1 = float(t1_text), float(s1_text)
            leg, _, part = name.partition(":")
            r = {"tau_before_MPa": t0 / 1e6, "tau_after_MPa": t1 / 1e6,
                 "sigma_before_MPa": s0 / 1e6, "sigma_after_MPa": s1 / 1e6,
                 "dtau_over_sigma": (t1 - t0) / max(s0, 1.0),
                 "dsigma_over_sigma": (s1 - s0) / max(s0, 1.0)}
            rest_raw, leg_raw = work / f"rest_{leg}_{part}.txt", work / f"raw_{leg}_{part}.txt"
            if rest_raw.is_file() and leg_raw.is_file():
                R, _ = read_raw(rest_raw)
                L, _ = read_raw(leg_raw)
                if len(R) >= 2 and len(L) >= 3:
                    tb, sb = L[-2, 2], L[-2, 3]       # the leg's last block mean (L[-1]: end row)
                    ta, sa = R[-1, 2], R[-1, 3]
                    tm, sm = R[len(R) // 2 - 1, 2], R[len(R) // 2 - 1, 3]
                    ref = max(sb, 1.0)
                    r = {f"{k}_instant": v for k, v in r.items()}
                    r.update({"tau_before_MPa": tb / 1e6, "tau_after_MPa": ta / 1e6,
                              "sigma_before_MPa": sb / 1e6, "sigma_after_MPa": sa / 1e6,
                              "dtau_over_sigma": (ta - tb) / ref, "dsigma_over_sigma": (sa - sb) / ref,
                              "dtau_over_sigma_second_half": (ta - tm) / ref,
                              "dsigma_over_sigma_second_half": (sa - sm) / ref,
                              # settlement (DEM length) from the plate's height at the stop (exact)
                              "du_dem_mm": float(R[-1, 1] - L[-1, 1]) * 1e3,
                              "rest_blocks": int(len(R))})
            out[leg] = r
    return out


def quasi_static_report(cfg, dv, H, series, work=None):
    rep = {"servo_tracking": _servo_tracking(series), "cnd_u_drift": _cnd_u_drift(series),
           "rest": rest_report(work) if work is not None else {},
           "inertial_number": _inertial_numbers(cfg, dv, H, series)}
    rate = _rate_halving(cfg, series)
    if rate:
        rep["rate_halving"] = rate
    rep.update(_virgin_ctd(series))
    rep["friction"] = _friction(series)
    return rep


def _servo_tracking(series) -> dict:
    """Servo tracking on CNL / CNS legs (averaged rows, after the first 5%)."""
    track = {}
    for name, (A, E, info) in series.items():
        kind = info["legs"][0].kind
        if kind in ("CNL", "CNS"):
            ok = ~np.isnan(E)
            if ok.sum() < 3:
                continue
            sig, tgt, gam = A[ok, 3], E[ok], A[ok, 0]
            sel = gam > gam.min() + 0.05 * (gam.max() - gam.min())
            rel = np.abs(sig[sel] - tgt[sel]) / np.maximum(tgt[sel], 1.0)
            track[name] = {"max_rel_error": float(rel.max()),
                           "rms_rel_error": float(np.sqrt(np.mean(rel ** 2))),
                           "mean_rel_error": float(np.mean((sig[sel] - tgt[sel])
                                                           / np.maximum(tgt[sel], 1.0)))}
    return track


def _cnd_u_drift(series) -> dict:
    """CND: drift of u."""
    return {name: {"u_drift_mm": float(np.max(np.abs(A[:, 1] - A[0, 1])) * 1e3)}
            for name, (A, _E, info) in series.items() if info["legs"][0].kind == "CND"}


def _inertial_numbers(cfg, dv, H, series) -> dict:
    """Inertial numbers of each leg, at its median and its low stress."""
    I = {}
    d = dv["d_mean"]
    for name, (A, _E, info) in series.items():
        leg = info["legs"][0]
        v = leg.params["v_comp"] if leg.kind == "CTD" else leg.params["v_shear"]
        rate = v / H
        sig = A[:, 3]
        sig_ref = max(np.median(sig[sig > 0]) if np.any(sig > 0) else 0, 1.0)
        smin = max(np.percentile(sig, 5), 1.0) if leg.kind != "CTD" else \
            max(np.min(sig[sig > 0.2e6]) if np.any(sig > 0.2e6) else 0.2e6, 1.0)
        I[name] = {"rate_1_per_s": rate,
                   "I_median": rate * d * math.sqrt(cfg.density / sig_ref),
                   "I_max": rate * d * math.sqrt(cfg.density / smin)}
    return I


def _rate_halving(cfg, series):
    """Rate check: the CNL at cns_sigma0 against the same at half the rate (None without both)."""
    st = sig_tag(cfg.cns_sigma0)
    a = series.get(f"cnl_{st}")
    b = series.get(f"ratecheck_cnl_{st}_halfrate")
    if not (a and b):
        return None
    A, B = a[0], b[0]
    gmax = min(A[:, 0].max(), B[:, 0].max())
    g = np.linspace(0.1 * gmax, gmax, 50)
    ta = np.interp(g, A[:, 0], A[:, 2])
    tb = np.interp(g, B[:, 0], B[:, 2])
    ua = np.interp(g, A[:, 0], A[:, 1])
    ub = np.interp(g, B[:, 0], B[:, 1])
    sig0 = cfg.cns_sigma0 * 1e6
    return {
        "path": f"cnl_{st}", "gamma_range_mm": [0.1 * gmax * 1e3, gmax * 1e3],
        "max_dtau_over_sigma0": float(np.max(np.abs(ta - tb)) / sig0),
        "rms_dtau_over_sigma0": float(np.sqrt(np.mean((ta - tb) ** 2)) / sig0),
        "max_du_mm": float(np.max(np.abs(ua - ub)) * 1e3),
        "u_range_mm": float((ua.max() - ua.min()) * 1e3)}


def _virgin_ctd(series) -> dict:
    """Virgin CTD: sigma at the paper's u values, u at the paper's sigma values ({} without it)."""
    v = series.get("ctd_virgin_load")
    if not v:
        return {}
    A = v[0]
    order = np.argsort(A[:, 1])
    out = {"virgin_ctd_sigma_at_u": {
        f"{uu:g}": float(np.interp(uu * 1e-3, A[order, 1], A[order, 3]) / 1e6)
        for uu in (0.07, 0.21, 0.35, 0.58)}, "virgin_ctd_u_at_sigma": {}}
    sig = A[:, 3]
    for s in (1, 5, 10, 20):
        idx = np.nonzero(sig >= s * 1e6)[0]
        if len(idx):
            out["virgin_ctd_u_at_sigma"][str(s)] = float(A[idx[0], 1] * 1e3)
    return out


def _friction(series) -> dict:
    """Friction angles of the shear legs, and their contractant-dilatant transitions."""
    phis = {}
    for name, (A, _E, info) in series.items():
        kind = info["legs"][0].kind
        if kind in ("CNL", "CND", "CNS") and not name.startswith(("ratecheck", "reversal")):
            ok = A[:, 3] > 0.05e6
            if ok.sum() < 3:
                continue
            entry = {"phi_m_max_deg": phi_m_max_deg(A[ok, 2], A[ok, 3])}
            tail = A[ok][A[ok, 0] > A[:, 0].max() - 1e-3]   # last mm
            if len(tail):
                entry["phi_m_last_mm_deg"] = float(math.degrees(math.atan(
                    np.mean(tail[:, 2] / tail[:, 3]))))
            f = cnd_features(A[:, 0], A[:, 2], A[:, 3]) if kind == "CND" else None
            if f and f["contractant"]:
                # contractant-dilatant transition: minimum of sigma
                entry["transition_gamma_mm"] = float((A[0, 0] + f["gamma_transition"]) * 1e3)
                entry["transition_tau_over_sigma"] = f["tau_transition"] / f["sigma_transition"]
                entry["transition_phi_deg"] = f["phi_c_deg"]
            if kind == "CNL":
                i = int(np.argmax(A[:, 1]))      # maximum closure
                entry["transition_gamma_mm"] = float(A[i, 0] * 1e3)
                entry["transition_phi_deg"] = float(math.degrees(math.atan(
                    A[i, 2] / A[i, 3])))
                entry["dilation_mm"] = float((A[i, 1] - A[-1, 1]) * 1e3)
            phis[name] = entry
    return phis


def length_scale(cfg, A):
    """Factor from DEM lengths to the paper's length convention.

    The mechanical response of the contact law (k_n proportional to R) is
    independent of the grain size in terms of strain, and the paper gives
    neither its grain sizes nor its gouge thickness, so one length scale is
    free: it is fixed by making the virgin CTD reach sigma_ref = ctd_max at
    the paper's u (0.58 mm at 20 MPa).  Both u and gamma are scaled by it."""
    if cfg.length_scale != "auto":
        lam = float(cfg.length_scale)
        return lam, {"rule": "fixed by configuration"}
    sig = A[:, 3]
    s_ref = cfg.ctd_max * 1e6
    idx = np.nonzero(sig >= s_ref)[0]
    if len(idx) == 0:
        s_ref = float(sig.max())
        idx = [int(np.argmax(sig))]
    i = int(idx[0])
    u_dem = float(np.interp(s_ref, sig[i - 1:i + 1], A[i - 1:i + 1, 1])) if i > 0 else float(A[i, 1])
    u_paper = paper_u_at(s_ref / 1e6) * 1e-3
    lam = u_paper / u_dem
    return lam, {"rule": f"virgin CTD: u = {u_paper * 1e3:.3g} mm at "
                         f"sigma = {s_ref / 1e6:.3g} MPa as in the paper's DEM",
                 "u_dem_m": u_dem, "u_paper_m": u_paper, "sigma_ref_Pa": s_ref}


def summary(qs):
    v = qs.get("virgin_ctd_sigma_at_u")
    if v:
        print("virgin CTD sigma (MPa) at u = 0.07/0.21/0.35/0.58 mm: " +
              " / ".join(f"{v[k]:.2f}" for k in v))
    t = qs.get("servo_tracking", {})
    if t:
        print("servo max rel. error: " + ", ".join(
            f"{k} {100 * x['max_rel_error']:.2f}%" for k, x in t.items()))
    r = qs.get("rate_halving")
    if r:
        print(f"rate halving: max |dtau|/sigma0 = {r['max_dtau_over_sigma0']:.3f}")
