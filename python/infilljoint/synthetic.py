"""Synthetic data folders: the deck's layout written from the relation
itself (a known parameter set plus noise), for tests and for running the
pipeline without DEM data."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import _core
from .outputs import atomic_output
from .paths import CND, CNL, CNS, CTD, drive, write_path
from .replay import leg_for


#: the deck's shear reversal, x gamma_end / 5 mm: forward, back, forward to these gammas
REVERSAL_GAMMAS = (2.0, 1.0, 3.0)


def synthetic_dataset(out, p=None, *, noise=0.01, seed=0, points=60, gamma_end=5.0,  # noqa: PLR0913
                      reversal=False) -> Path:
    """Writes a data folder in the DEM deck's layout (CSV legs + index.json)
    from the relation itself with parameters p (default: Table 2 perturbed)
    plus Gaussian noise of `noise` x the range of tau and sigma (and u) on
    each leg (first rows exact). Same paths as issue 4 asks of the deck.
    p may carry the extensions (the data are then those of the extended
    relation). With `reversal`, also the deck's shear reversal legs from
    5 MPa (CND, CNL, CNS at K = 10 MPa/mm, through REVERSAL_GAMMAS x
    gamma_end / 5 mm; reversal_*.csv, `points` rows per stretch)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if p is None:
        p = _core.Parameters(N_gamma0=2.7, N_gamma_dil=3.1, G_gamma0=4.1, G_gammaf=1.1, N_u0=21.0, N_uf=7.0,
                             G_u_max_plus=4.2, G_u_max_minus=16.0, phi_deg=30.0, phi_c_deg=11.0)
    rng = np.random.default_rng(seed)
    index = []

    def run(legs, start=None, n=points):
        """Legs driven from start. Returns a list of per-leg row dicts."""
        legs = list(legs) if isinstance(legs, (list, tuple)) else [legs]
        j = start or _core.Joint(p)
        res = []
        for leg in legs:
            r = drive(p, leg, start=j, points=n)
            res.append({k: np.array(getattr(r, k), float) for k in ("gamma", "u", "tau", "sigma")})
            j = r.final
        return res

    def put(name, kind, d, sigma0, K=0.0, history="virgin", before=()):
        d = {k: np.array(v, float) for k, v in d.items()}
        for k in ("tau", "sigma", "u"):
            if (kind == "CTD" and k == "u") or (kind == "CND" and k == "u"):
                continue
            e = noise * max(np.ptp(d[k]), 1e-12) * rng.standard_normal(len(d[k]))
            e[0] = 0.0
            d[k] = d[k] + e
        d["sigma"] = np.maximum(d["sigma"], 0.0)
        write_path(out / name, d["gamma"], d["u"], d["tau"], d["sigma"])
        index.append({"file": name, "kind": kind, "sigma0": sigma0, "K": K, "history": history,
                      "before": ["virgin sample", *before]})  # the deck's form (data.link_history)

    def at(s):
        return drive(p, CTD(sigma=s), points=20).final

    a, b = run([CTD(sigma=20.0), CTD(sigma=0.2)])
    put("ctd_virgin_load.csv", "CTD", a, 0.0)
    put("ctd_virgin_unload.csv", "CTD", b, 20.0, history="virgin CTD to 20 MPa", before=["ctd_virgin_load"])
    for s in (1.0, 5.0, 10.0, 20.0):
        j, hist = at(s), [f"ctd_virgin_load up to sigma={s:g} MPa"]
        put(f"cnd_{s:g}MPa.csv", "CND", run(CND(gamma=gamma_end), j)[0], s, history=f"virgin CTD to {s:g} MPa",
            before=hist)
        put(f"cnl_{s:g}MPa.csv", "CNL", run(CNL(gamma=gamma_end), j)[0], s, history=f"virgin CTD to {s:g} MPa",
            before=hist)
    j5, hist5 = at(5.0), ["ctd_virgin_load up to sigma=5 MPa"]
    for K in (2.0, 10.0, 50.0):
        put(f"cns_5MPa_K{K:g}.csv", "CNS", run(CNS(gamma=gamma_end, stiffness=K), j5)[0], 5.0, K=K,
            history="virgin CTD to 5 MPa", before=hist5)
    for g0 in (0.5, 1.0, 2.0, 4.0):
        j = drive(p, CNL(gamma=g0), start=j5, points=20).final
        a, b = run([CTD(sigma=1.0), CTD(sigma=10.0)], j)
        cut = hist5 + [f"cnl_5MPa up to gamma={g0:g} mm"]
        put(f"ctd_after_cnl5_g{g0:g}_unload.csv", "CTD", a, float(a["sigma"][0]),
            history=f"CNL at 5 MPa to gamma {g0:g} mm", before=cut)
        put(f"ctd_after_cnl5_g{g0:g}_reload.csv", "CTD", b, float(b["sigma"][0]),
            history=f"CNL at 5 MPa to gamma {g0:g} mm, CTD unloading to 1 MPa",
            before=cut + [f"ctd_after_cnl5_g{g0:g}_unload"])
    c = drive(p, CND(gamma=1.0), start=j5, points=20).final
    a, b = run([CTD(sigma=15.0), CTD(sigma=2.0)], c)
    cut = hist5 + ["cnd_5MPa up to gamma=1 mm"]
    put("ctd_after_cnd5_g1_ctd15_load.csv", "CTD", a, float(a["sigma"][0]),
        history="CND from 5 MPa to gamma 1 mm", before=cut)
    put("ctd_after_cnd5_g1_ctd15_unload.csv", "CTD", b, float(b["sigma"][0]),
        history="CND from 5 MPa to gamma 1 mm, CTD to 15 MPa", before=cut + ["ctd_after_cnd5_g1_ctd15_load"])
    reversals = (("CND", "cnd_5MPa", 0.0), ("CNL", "cnl_5MPa", 0.0), ("CNS", "cns_5MPa_K10", 10.0))
    for kind, tag, K in reversals if reversal else ():
        parts = run([leg_for(kind, g * gamma_end / 5.0, K) for g in REVERSAL_GAMMAS], j5)
        d = {k: np.concatenate([parts[0][k]] + [r[k][1:] for r in parts[1:]]) for k in parts[0]}   # one file
        put(f"reversal_{tag}.csv", kind, d, 5.0, K=K, history="virgin CTD to 5 MPa", before=hist5)
    with atomic_output(out / "index.json") as tmp:
        tmp.write_text(json.dumps({"source": "synthetic: the relation itself plus noise", "parameters": p.to_dict(),
                                   "noise": noise, "seed": seed, "files": index}, indent=2))
    return out
