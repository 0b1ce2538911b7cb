"""The reversal study (docs/notes/2026-12-24-reversal-extension.md): the five
figures of docs/reference/shear-reversal.md for the DEM's reversal legs and
for the relation with each candidate form of the step back.

    python tools/reversal_study.py DEM_DIR CALIBRATION_JSON [--set NAME=VALUE ...] [--seed-with DIR]

DEM_DIR holds reversal_cnd_sigma05.csv, reversal_cnl_sigma05.csv and
reversal_cns_sigma05_K20.csv (mm, MPa; 0 -> 2 -> 1 -> 3 mm from 5 MPa);
CALIBRATION_JSON is a calibration.json whose "parameters" start every
candidate. --seed-with DIR (another seed's monotonic cnd_sigma05.csv,
cnl_sigma05.csv, cns_sigma05_K20.csv) gives the scale of the seed spread:
the RMS difference of the two seeds over the reversal leg's first 2 mm. The compiled relation (ij.drive) gives the paper's relation and
the reversal_contraction extension; the mirror candidates, which are not in
the core, are eq. 13 stepped explicitly with their moduli (checked here
against ij.drive on the paper's relation).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import infilljoint as ij
from infilljoint.calibration import reversal_parts
from infilljoint.fitresult import EXTENSIONS, TABLE2

LEGS = {"CND": "reversal_cnd_sigma05", "CNL": "reversal_cnl_sigma05", "CNS": "reversal_cns_sigma05_K20"}
K_CNS = 20.0
TURNS = (2.0, 1.0, 3.0)


def dem_parts(folder: Path, name: str, kind: str) -> list:
    """The leg's rows (gamma, u, tau, sigma) split at the turns of gamma, u from its first row."""
    parts = reversal_parts(folder / f"{name}.csv", kind, K_CNS if kind == "CNS" else 0.0)
    u0 = parts[0].u[0]
    return [np.column_stack([q.gamma, q.u - u0, q.tau, q.sigma]) for q in parts]


def _leg(kind: str, g: float):
    return {"CND": ij.CND(gamma=g), "CNL": ij.CNL(gamma=g), "CNS": ij.CNS(gamma=g, stiffness=K_CNS)}[kind]


def relation_parts(p, kind: str) -> list:
    """The compiled relation on the reversal leg, from CTD to 5 MPa."""
    st = ij.drive(p, [ij.CTD(sigma=5.0)]).final
    out = []
    for g in TURNS:
        r = ij.drive(p, [_leg(kind, g)], start=st, points=400)
        st = r.final
        out.append(np.column_stack([r.gamma, r.u, r.tau, r.sigma]))
    u0 = out[0][0, 1]
    for a in out:
        a[:, 1] -= u0
    return out


class Explicit:
    """Eq. 13 stepped explicitly (h = 1e-3 mm) with the paper's moduli and, for
    dgamma' < 0, a candidate's gamma column of P- (Table 2 formulas, no other
    extension): "paper", "mirror" (the forward moduli at x'' = -x: G_gamma0 -
    (G_gamma0 - G_gammaf) f(-x), N_gamma0) or "mirror_normal" (G_gamma0, N_gamma0)."""

    def __init__(self, p, form: str):
        self.d, self.form = p.to_dict(), form
        self.t, self.tc = p.tan_phi, p.tan_phi_c
        b = self.d["stiffness_decay_base"]
        self.Na = (b * self.d["N_u0"] - self.d["N_uf"]) / (b - 1)
        self.Nb = (self.d["N_u0"] - self.d["N_uf"]) / (b - 1)

    def f(self, x):
        return (1 - math.exp(-x / self.t)) / (1 - math.exp(-1))

    def moduli(self, x, sigma):
        d = self.d
        k = (max(sigma, 0.0) / d["sigma_ref"]) ** d["normal_exponent"]
        Nu = (self.Na - self.Nb * math.exp(math.log(d["stiffness_decay_base"]) * x / self.t)) * k
        G0, Gf, f = d["G_gamma0"], d["G_gammaf"], self.f(x)
        Gp = 0.0 if x >= self.t else G0 - (G0 - Gf) * f
        Np = 0.0 if x >= self.t else (-d["N_gamma0"] if x < self.tc else d["N_gamma_dil"])
        Gm, Nm = G0, (-d["N_gamma0"] if x < self.tc else d["dilatancy_unload_ratio"] * d["N_gamma_dil"])
        if self.form == "mirror":
            Gm, Nm = G0 - (G0 - Gf) * self.f(-x), d["N_gamma0"]
        elif self.form == "mirror_normal":
            Nm = d["N_gamma0"]
        Pp = np.array([[Gp, d["G_u_max_plus"] * f], [Np, Nu]])
        Pm = np.array([[Gm, d["G_u_max_minus"] * f], [Nm, d["normal_unload_ratio"] * Nu]])
        return Pp, Pm

    def increment(self, tau, sigma, dg, du):
        o = 1.0 if tau > 0 or (tau == 0 and dg >= 0) else -1.0
        x = min(max(o * tau / sigma, 0.0), self.t) if sigma > 0 else 0.0
        Pp, Pm = self.moduli(x, sigma)
        v = np.array([o * dg, du])
        n = math.hypot(*v)
        r = 0.5 * (Pp + Pm) @ v + 0.5 * (Pp - Pm) @ (v * v) / n
        return o * r[0], r[1]

    def leg(self, state, g_to, kind, h=1e-3):
        g, u, tau, sig = state
        rows = [state]
        n = max(1, int(round(abs(g_to - g) / h)))
        dg = (g_to - g) / n
        for _ in range(n):
            du = 0.0
            if kind != "CND":
                def cond(du_, tau=tau, sig=sig):
                    return self.increment(tau, sig, dg, du_)[1] + (K_CNS * du_ if kind == "CNS" else 0.0)
                lo, hi = -50 * abs(dg), 50 * abs(dg)
                flo = cond(lo)
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if (cond(mid) > 0) == (flo > 0):
                        lo = mid
                    else:
                        hi = mid
                du = 0.5 * (lo + hi)
            dt, ds = self.increment(tau, sig, dg, du)
            g, u, tau, sig = g + dg, u + du, tau + dt, max(sig + ds, 1e-12)
            tau = math.copysign(min(abs(tau), self.t * sig), tau)
            rows.append((g, u, tau, sig))
        return np.array(rows)

    def parts(self, kind):
        st = (0.0, 0.0, 0.0, 5.0)
        out = []
        for g in TURNS:
            a = self.leg(st, g, kind)
            st = tuple(a[-1])
            out.append(a)
        return out


def _slope(a, j, lo, hi):
    sel = (a[:, 0] >= lo) & (a[:, 0] <= hi)
    return float(np.polyfit(a[sel, 0], a[sel, j], 1)[0])


def figures(parts) -> dict:
    """The five figures (the fifth, the spread, is the DEM's and is reported apart)."""
    a, b, c = parts[:3]
    gt, g1 = a[-1, 0], c[0, 0]
    neg = np.flatnonzero(b[:, 2] <= 0)
    return {
        "tau_turn": a[-1, 2], "x_turn": a[-1, 2] / a[-1, 3],
        "1 G_back": _slope(b, 2, gt - 0.2, gt),                 # dtau/dgamma, first 0.2 mm back
        "2 dsig_back": _slope(b, 3, gt - 0.2, gt),              # dsigma/dgamma, first 0.2 mm back
        "2 close_back": -_slope(b, 1, gt - 0.2, gt),            # closure per mm back, first 0.2 mm
        "2 close_late": -_slope(b, 1, gt - 1.0, gt - 0.6),      # closure per mm back, last 0.4 mm
        "3 back_to_0": gt - b[neg[0], 0] if len(neg) else math.nan,
        "3 x_end": b[-1, 2] / b[-1, 3] if b[-1, 3] > 0 else math.nan,
        "3 sig_end": b[-1, 3],
        "4 G_reload": _slope(c, 2, g1, g1 + 0.2),
        "4 tau_3mm": c[-1, 2], "4 sig_3mm": c[-1, 3], "4 u_3mm": c[-1, 1],
    }


def rms(model, data) -> dict:
    """RMS differences on the back and reload parts, each quantity taken from
    the part's first row (model and DEM from their own turn, so that the
    offset the monotonic calibration leaves at the turn is not counted)."""
    out = {}
    for k, part in ((1, "back"), (2, "reload")):
        m, d = model[k], data[k]
        o = np.argsort(m[:, 0])
        at = np.column_stack([np.interp(d[:, 0] - d[0, 0] + m[0, 0], m[o, 0], m[o, j]) for j in range(4)])
        for q, j in (("tau", 2), ("u", 1), ("sigma", 3)):
            out[f"{part} {q}"] = float(np.sqrt(np.mean(((at[:, j] - m[0, j]) - (d[:, j] - d[0, j])) ** 2)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dem", type=Path)
    ap.add_argument("calibration", type=Path)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a compiled candidate: parameters on top of the calibration (repeatable, ';' joins several)")
    ap.add_argument("--seed-with", type=Path, help="another seed's folder of monotonic legs")
    ap.add_argument("--no-mirror", action="store_true", help="skip the explicitly stepped mirror candidates")
    a = ap.parse_args(argv)
    base = json.loads(a.calibration.read_text())["parameters"]
    p0 = ij.Parameters(**base)
    # the explicit stepping has the paper's formulas only: the mirror candidates need a base without extensions
    extended = any(base.get(k, TABLE2[k]) != TABLE2[k] for k in EXTENSIONS)
    compiled = {"paper": p0}
    for spec in a.set:
        kv = dict(s.split("=") for s in spec.split(";"))
        compiled[spec] = ij.Parameters(**{**base, **{k: float(v) for k, v in kv.items()}})
    for kind, name in LEGS.items():
        data = dem_parts(a.dem, name, kind)
        rows = {"DEM": figures(data)}
        errs = {}
        check = math.nan
        if not (extended or a.no_mirror):
            ex, ref = Explicit(p0, "paper").parts(kind), relation_parts(p0, kind)
            check = max(abs(e[-1, 2] - r[-1, 2]) for e, r in zip(ex, ref))  # tau at each part's end
        for label, p in compiled.items():
            parts = relation_parts(p, kind)
            rows[label] = figures(parts)
            errs[label] = rms(parts, data)
        for form in ("mirror", "mirror_normal") if not (extended or a.no_mirror) else ():
            parts = Explicit(p0, form).parts(kind)
            rows[form] = figures(parts)
            errs[form] = rms(parts, data)
        if a.seed_with is not None:
            other = np.loadtxt(a.seed_with / f"{name.removeprefix('reversal_')}.csv", delimiter=",", skiprows=1)
            first = data[0]
            at = {j: np.interp(first[:, 0], other[:, 0], other[:, j] - other[0, j] * (j == 1)) for j in (1, 2, 3)}
            seed = {q: float(np.sqrt(np.mean((at[j] - first[:, j]) ** 2))) for q, j in (("u", 1), ("tau", 2), ("sigma", 3))}
            print(f"\nseed spread scale ({a.seed_with} against this seed, 0-2 mm): tau {seed['tau']:.3f} MPa, "
                  f"u {seed['u']:.3f} mm, sigma {seed['sigma']:.3f} MPa")
        print(f"\n## {kind}: {name} (explicit eq. 13 vs ij.drive on the paper's relation: tau at the part ends within {check:.3f} MPa)\n")
        keys = list(rows["DEM"])
        print("| | " + " | ".join(keys) + " |")
        print("|---" * (len(keys) + 1) + "|")
        for label, f in rows.items():
            print(f"| {label} | " + " | ".join(f"{f[k]:.3f}" for k in keys) + " |")
        normal = "u" if kind == "CNL" else "sigma"
        print(f"\nRMS against the DEM of the change from each part's first row (MPa; u in mm): "
              f"back tau, back {normal}, reload tau, reload {normal}\n")
        for label, e in errs.items():
            print(f"- {label}: {e['back tau']:.3f}, {e['back ' + normal]:.3f}, {e['reload tau']:.3f}, "
                  f"{e['reload ' + normal]:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
