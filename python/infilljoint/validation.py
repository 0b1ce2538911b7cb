"""Validation of the calibrated relation on paths it was not fitted to.

`run_validation(data_dir, out)`:
1. reads a data folder (CSV legs in the contract layout and an index.json
   giving each file's kind CTD/CND/CNL/CNS, sigma0, K, history),
2. calibrates on the CND and CTD legs and on part of the CNL shears (by
   default the lowest and the highest sigma0, as the paper's Fig. 8 reads the
   friction angle from two CNL shears),
3. predicts the other CNL shears and every CNS shear with the calibrated
   parameters, no further fitting, and reports per path the RMS error of
   tau(gamma) and u(gamma) (CNL) or tau(gamma) and sigma(gamma) (CNS),
   normalised by the range of the data quantity over the path,
4. compares the data with the paper's DEM (virgin CTD sigma at u = 0.07,
   0.21, 0.35, 0.58 mm; macroscopic friction angle; contractant-dilatant
   transition angle; initial CND slopes; no peak under CNL),
5. draws Figs. 14-17 in the paper's style (data solid, relation dotted).

`synthetic_dataset(out)` writes a data folder of the same layout from the
relation itself (a known parameter set plus noise), for tests and for running
the pipeline without DEM data.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import _core
from .calibration import (TABLE2, CalibrationResult, PathData, calibrate, load_path, normalized_rms,
                          replay)
from .paths import CND, CNL, CNS, CTD, drive, write_path

#: the paper's DEM (Figure 5 caption, Table 2, sections 3.3, 5.1)
PAPER_DEM = {
    "ctd_u_mm": (0.07, 0.21, 0.35, 0.58),
    "ctd_sigma_MPa": (1.0, 5.0, 10.0, 20.0),
    "phi_deg": 29.0,
    "phi_c_deg": 12.0,
    "N_gamma0": 2.4,
    "G_gamma0": 3.8,
}
GOAL_RMS = 0.10
CHECK_PREFIXES = ("ratecheck",)


# ------------------------------------------------------------------ dataset

def _kind_from_name(name: str) -> str | None:
    low = Path(name).name.lower()
    for k in ("ctd", "cnd", "cnl", "cns"):
        if low.startswith(k) or f"_{k}" in low or f"-{k}" in low:
            return k.upper()
    return None


def _index_entries(index_file: Path) -> list:
    meta = json.loads(index_file.read_text())
    entries = meta.get("files", meta.get("legs", meta)) if isinstance(meta, dict) else meta
    out = []
    if isinstance(entries, dict):
        for name, info in entries.items():
            if isinstance(info, dict):
                out.append({"file": name, **info})
    else:
        for e in entries:
            if isinstance(e, dict):
                out.append(dict(e))
            elif isinstance(e, str):
                out.append({"file": e})
    return out


def _num(info: dict, *keys, default=None):
    for k in keys:
        v = info.get(k)
        if v is not None:
            try:
                return float(v)
            except (TypeError, ValueError):
                pass
    return default


def load_dataset(data_dir, include_checks: bool = False) -> list:
    """The legs of a data folder as PathData, kinds from index.json (keys
    file/path/name, kind, sigma_target_MPa/sigma0/sigma0_MPa, K/K_MPa_per_mm,
    history/before) or, without an index, from the file names (ctd_*, cnd_*,
    cnl_*, cns_*). Files named ratecheck* (rate-convergence repeats) are
    skipped unless include_checks. Raises ValueError naming the file for a
    bad leg."""
    data_dir = Path(data_dir)
    if data_dir.is_file():
        return load_files([data_dir])
    index = data_dir / "index.json"
    paths = []
    if index.exists():
        for e in _index_entries(index):
            name = e.get("file") or e.get("path") or e.get("name") or e.get("csv")
            if not name:
                continue
            f = data_dir / name
            if f.suffix.lower() != ".csv" or not f.exists():
                continue
            if not include_checks and Path(name).name.startswith(CHECK_PREFIXES):
                continue  # convergence checks (the same path at another rate), not paths of the paper
            kind = str(e.get("kind") or e.get("type") or _kind_from_name(name) or "").upper()
            if kind not in ("CTD", "CND", "CNL", "CNS"):
                continue
            K = _num(e, "K", "stiffness", "K_MPa_per_mm", "KnC", default=0.0)
            p = load_path(f, kind, name=str(f), stiffness=K, info=e)
            paths.append(p)
    else:
        paths = load_files(sorted(data_dir.glob("*.csv")))
    if not paths:
        raise ValueError(f"{data_dir}: no CTD/CND/CNL/CNS legs found (index.json or ctd_/cnd_/cnl_/cns_*.csv)")
    return paths


def load_files(files) -> list:
    """Legs from explicit CSV files; the kind comes from an index.json next to
    the file when it lists it, else from the file name."""
    out = []
    for f in map(Path, files):
        info, kind = {}, None
        idx = f.parent / "index.json"
        if idx.exists():
            for e in _index_entries(idx):
                if Path(str(e.get("file") or e.get("path") or e.get("name") or "")).name == f.name:
                    info = e
                    kind = str(e.get("kind") or "").upper() or None
        kind = kind or _kind_from_name(f.name)
        if kind is None:
            raise ValueError(f"{f}: cannot tell the kind of path (CTD/CND/CNL/CNS): list it in index.json "
                             "or start its name with ctd_, cnd_, cnl_ or cns_")
        K = _num(info, "K", "stiffness", "K_MPa_per_mm", "KnC", default=0.0)
        out.append(load_path(f, kind, name=str(f), stiffness=K, info=info))
    return out


def _sigma0(p: PathData) -> float:
    v = _num(p.info, "sigma_target_MPa", "sigma0", "sigma0_MPa")
    return float(v) if v is not None else float(p.sigma[0])


def _is_primary_shear(p: PathData) -> bool:
    """A CNL/CNS shear from an unsheared (gamma = 0, tau = 0) state: the paper's validation paths."""
    return abs(p.tau[0]) <= 0.02 * max(abs(p.sigma[0]), 1e-12) + 1e-9


def split(paths: list, cnl_calibration=None) -> tuple:
    """(calibration dict cnd/ctd/cnl, validation list). CNL shears whose
    sigma0 is in cnl_calibration (default: the lowest and the highest sigma0
    of the unsheared-start CNL shears; only the highest if there are two; none
    if one) go to calibration, all other CNL legs at other sigma0 and every
    CNS leg to validation. CNL legs that start from a sheared state (partial
    shears before a CTD) go with their sigma0."""
    cnl = [p for p in paths if p.kind == "CNL"]
    levels = sorted({round(_sigma0(p), 3) for p in cnl if _is_primary_shear(p)})
    if cnl_calibration is None:
        cal_levels = set(levels[:1] + levels[-1:]) if len(levels) >= 3 else set(levels[-1:]) if len(levels) == 2 else set()
    else:
        cal_levels = {round(float(s), 3) for s in cnl_calibration}
    near = lambda s: any(abs(s - c) <= 0.05 * max(c, 0.1) for c in cal_levels)
    cal = {"cnd": [p for p in paths if p.kind == "CND"], "ctd": [p for p in paths if p.kind == "CTD"],
           "cnl": [p for p in cnl if near(_sigma0(p))]}
    val = [p for p in cnl if not near(_sigma0(p))] + [p for p in paths if p.kind == "CNS"]
    return cal, val


# --------------------------------------------------------------- validation

def predict(parameters, paths, tol=1e-6, phi_law=None, max_points=400) -> dict:
    """Per path: the relation's prediction (no fitting) and the normalised RMS
    errors. Returns name -> {"kind", "sigma0", "K", "rms": {q: e}, "worst",
    "data": PathData, "pred": arrays}."""
    out = {}
    for p in paths:
        ps = p.subsample(max_points)
        entry = {"kind": p.kind, "sigma0": _sigma0(p), "K": p.stiffness, "data": ps}
        try:
            pr = replay(parameters, ps, tol=tol, phi_law=phi_law)
            entry["pred"] = pr
            entry["rms"] = normalized_rms(ps, pr)
            entry["worst"] = max(v for v in entry["rms"].values() if math.isfinite(v))
        except (ValueError, RuntimeError) as e:
            entry["pred"], entry["rms"], entry["worst"], entry["error"] = None, {}, float("nan"), str(e)
        out[p.name] = entry
    return out


# -------------------------------------------------------- DEM vs the paper

def _virgin_ctd_loading(paths):
    for p in paths:
        if p.kind == "CTD" and p.u[-1] > p.u[0] and abs(p.tau[0]) < 1e-6 + 0.02 * p.sigma.max() \
                and p.sigma[0] <= 0.05 * p.sigma.max():
            return p
    return None


def _cnd_features(p: PathData) -> dict | None:
    if not (p.gamma[-1] > p.gamma[0] and p.sigma[0] > 0):
        return None
    dg = p.gamma - p.gamma[0]
    i = int(np.argmin(p.sigma))
    if i < 2 or dg[i] <= 0:
        return {"sigma0": _sigma0(p), "contractant": False}
    k = max(3, int(np.searchsorted(dg, 0.25 * dg[i])))
    k = min(k, i + 1)
    G0 = float(np.polyfit(dg[:k], p.tau[:k] - p.tau[0], 1)[0]) if k >= 2 else float("nan")
    return {"sigma0": _sigma0(p), "contractant": True,
            "N_gamma0": float(-(p.sigma[i] - p.sigma[0]) / dg[i]),
            "G_gamma0": G0,
            "phi_c_deg": float(math.degrees(math.atan(p.tau[i] / max(p.sigma[i], 1e-12)))),
            "gamma_transition": float(dg[i])}


def dem_vs_paper(paths: list, fit: CalibrationResult | None = None) -> dict:
    """The comparison table of the data folder with the paper's DEM."""
    rows = []
    v = _virgin_ctd_loading(paths)
    for u, s_paper in zip(PAPER_DEM["ctd_u_mm"], PAPER_DEM["ctd_sigma_MPa"]):
        s = float(np.interp(u, v.u - v.u[0], v.sigma)) if v is not None and (v.u[-1] - v.u[0]) >= u else float("nan")
        rel = float(((2 * fit.parameters.N_u0 * u / (3 * fit.parameters.sigma_ref ** (1 / 3))) ** 1.5)
                    if fit is not None and abs(fit.parameters.normal_exponent - 1 / 3) < 1e-12 else float("nan"))
        rows.append({"quantity": f"virgin CTD sigma at u = {u} mm (MPa)", "paper": s_paper, "data": s, "relation": rel})
    cnl = [p for p in paths if p.kind == "CNL" and _is_primary_shear(p) and p.gamma[-1] > p.gamma[0]]
    phim = [float(np.degrees(np.arctan(np.max(p.tau[1:] / np.maximum(p.sigma[1:], 1e-12))))) for p in cnl]
    rows.append({"quantity": "macroscopic friction angle phi, max mobilised on CNL (deg)", "paper": PAPER_DEM["phi_deg"],
                 "data": max(phim) if phim else float("nan"),
                 "relation": fit.parameters.phi_deg if fit else float("nan")})
    feats = [f for f in (_cnd_features(p) for p in paths if p.kind == "CND") if f and f.get("contractant")]
    med = lambda k: float(np.median([f[k] for f in feats])) if feats else float("nan")
    rows.append({"quantity": "contractant-dilatant transition angle phi_c, at min sigma on CND (deg)",
                 "paper": PAPER_DEM["phi_c_deg"], "data": med("phi_c_deg"),
                 "relation": fit.parameters.phi_c_deg if fit else float("nan")})
    rows.append({"quantity": "initial CND slope N_gamma0 = -dsigma/dgamma, contractant part (MPa/mm)",
                 "paper": PAPER_DEM["N_gamma0"], "data": med("N_gamma0"),
                 "relation": fit.parameters.N_gamma0 if fit else float("nan")})
    rows.append({"quantity": "initial CND slope G_gamma0 = dtau/dgamma (MPa/mm)", "paper": PAPER_DEM["G_gamma0"],
                 "data": med("G_gamma0"), "relation": fit.parameters.G_gamma0 if fit else float("nan")})
    def peak(tau):
        tau = np.asarray(tau, float)
        w = max(1, len(tau) // 20)
        sm = np.convolve(tau, np.ones(w) / w, mode="valid")  # running mean over 5% of the rows
        return float(np.max(sm) / sm[-1]) if sm[-1] > 0 else float("nan")

    peaks = []
    for p in cnl:
        e = {"sigma0": _sigma0(p), "tau_max_over_tau_end": peak(p.tau)}
        if fit is not None:
            try:
                e["relation"] = peak(replay(fit.parameters, p.subsample(200), phi_law=fit.phi_law)["tau"])
            except (ValueError, RuntimeError):
                e["relation"] = float("nan")
        peaks.append(e)
    worst_peak = max((q["tau_max_over_tau_end"] for q in peaks), default=float("nan"))
    rel_peak = max((q.get("relation", float("nan")) for q in peaks), default=float("nan"))
    rows.append({"quantity": "CNL peak: max tau / tau at the end, running mean over 5% of rows (1 = no peak)",
                 "paper": 1.0, "data": worst_peak, "relation": rel_peak})
    return {"rows": rows, "cnd": feats, "cnl_peaks": peaks, "cnl_phi_m_max_deg": phim,
            "virgin_ctd": v.name if v is not None else None}


# ------------------------------------------------------------------ figures

def _figures(fit, cal, val_pred, out: Path, tol) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    files = []

    def rep(p):
        ps = p.subsample(300)
        try:
            return ps, replay(fit.parameters, ps, tol=tol, phi_law=fit.phi_law)
        except (ValueError, RuntimeError):
            return ps, None

    def save(fig, name, title):
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        f = out / name
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))

    # Fig. 14: CND calibration
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for i, p in enumerate(sorted(cal["cnd"], key=_sigma0)):
        ps, pr = rep(p)
        c = colors[i % len(colors)]
        lab = f"sigma0 {_sigma0(p):g}"
        ax[0].plot(ps.gamma, ps.tau, "-", color=c, lw=1.2, label=lab)
        ax[1].plot(ps.gamma, ps.sigma, "-", color=c, lw=1.2, label=lab)
        if pr is not None:
            ax[0].plot(pr["gamma"], pr["tau"], ":", color=c, lw=2)
            ax[1].plot(pr["gamma"], pr["sigma"], ":", color=c, lw=2)
    ax[0].set(xlabel="gamma (mm)", ylabel="tau (MPa)")
    ax[1].set(xlabel="gamma (mm)", ylabel="sigma (MPa)")
    ax[0].legend(fontsize=8)
    save(fig, "fig14_cnd_calibration.png", "CND calibration paths: data (solid), calibrated relation (dotted)")

    # Fig. 15: CTD calibration
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for i, p in enumerate(cal["ctd"]):
        ps, pr = rep(p)
        c = colors[i % len(colors)]
        ax[0].plot(ps.u, ps.sigma, "-", color=c, lw=1.2)
        ax[1].plot(ps.u, ps.tau, "-", color=c, lw=1.2)
        if pr is not None:
            ax[0].plot(pr["u"], pr["sigma"], ":", color=c, lw=2)
            ax[1].plot(pr["u"], pr["tau"], ":", color=c, lw=2)
    ax[0].set(xlabel="u (mm)", ylabel="sigma (MPa)")
    ax[1].set(xlabel="u (mm)", ylabel="tau (MPa)")
    save(fig, "fig15_ctd_calibration.png", "CTD calibration paths (virgin and from sheared states): data solid, relation dotted")

    # Fig. 16: CNL (validation, with the calibration shears in grey)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    i = 0
    for p in sorted(cal["cnl"], key=_sigma0):
        if not _is_primary_shear(p):
            continue
        ps, pr = rep(p)
        ax[0].plot(ps.gamma, ps.u, "-", color="0.6", lw=1)
        ax[1].plot(ps.gamma, ps.tau, "-", color="0.6", lw=1, label=f"sigma0 {_sigma0(p):g} (calibration)")
        if pr is not None:
            ax[0].plot(pr["gamma"], pr["u"], ":", color="0.4", lw=1.5)
            ax[1].plot(pr["gamma"], pr["tau"], ":", color="0.4", lw=1.5)
    for name, e in sorted(val_pred.items(), key=lambda kv: kv[1]["sigma0"]):
        if e["kind"] != "CNL":
            continue
        ps, pr, c = e["data"], e["pred"], colors[i % len(colors)]
        i += 1
        lab = f"sigma0 {e['sigma0']:g}: RMS tau {e['rms'].get('tau', float('nan')):.3f}, u {e['rms'].get('u', float('nan')):.3f}"
        ax[0].plot(ps.gamma, ps.u, "-", color=c, lw=1.2)
        ax[1].plot(ps.gamma, ps.tau, "-", color=c, lw=1.2, label=lab)
        if pr is not None:
            ax[0].plot(pr["gamma"], pr["u"], ":", color=c, lw=2)
            ax[1].plot(pr["gamma"], pr["tau"], ":", color=c, lw=2)
    ax[0].set(xlabel="gamma (mm)", ylabel="u (mm)  (< 0: dilation)")
    ax[1].set(xlabel="gamma (mm)", ylabel="tau (MPa)")
    ax[1].legend(fontsize=7)
    save(fig, "fig16_cnl_validation.png", "CNL validation: data (solid), predicted by the calibrated relation (dotted)")

    # Fig. 17: CNS validation
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    i = 0
    for name, e in sorted(val_pred.items(), key=lambda kv: kv[1]["K"]):
        if e["kind"] != "CNS":
            continue
        ps, pr, c = e["data"], e["pred"], colors[i % len(colors)]
        i += 1
        lab = f"K {e['K']:g} MPa/mm: RMS tau {e['rms'].get('tau', float('nan')):.3f}, sigma {e['rms'].get('sigma', float('nan')):.3f}"
        ax[0].plot(ps.gamma, ps.tau, "-", color=c, lw=1.2, label=lab)
        ax[1].plot(ps.gamma, ps.sigma, "-", color=c, lw=1.2)
        ax[2].plot(ps.sigma, ps.tau, "-", color=c, lw=1.2)
        if pr is not None:
            ax[0].plot(pr["gamma"], pr["tau"], ":", color=c, lw=2)
            ax[1].plot(pr["gamma"], pr["sigma"], ":", color=c, lw=2)
            ax[2].plot(pr["sigma"], pr["tau"], ":", color=c, lw=2)
    if i:
        s = np.linspace(0, max(ax[2].get_xlim()[1], 1e-3), 2)
        ax[2].plot(s, s * math.tan(math.radians(fit.parameters.phi_deg)), "k--", lw=0.8, label="tau = sigma tan(phi)")
        ax[2].legend(fontsize=7)
    ax[0].set(xlabel="gamma (mm)", ylabel="tau (MPa)")
    ax[1].set(xlabel="gamma (mm)", ylabel="sigma (MPa)")
    ax[2].set(xlabel="sigma (MPa)", ylabel="tau (MPa)")
    ax[0].legend(fontsize=7)
    save(fig, "fig17_cns_validation.png", "CNS validation: data (solid), predicted by the calibrated relation (dotted)")
    return files


# ----------------------------------------------------------------- pipeline

def _fmt(v, spec=".3g"):
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def validation_table(pred: dict) -> list:
    rows = []
    for name, e in pred.items():
        rows.append({"path": Path(name).name, "kind": e["kind"], "sigma0": e["sigma0"], "K": e["K"],
                     **{f"rms_{q}": v for q, v in e["rms"].items()}, "worst": e["worst"],
                     **({"error": e["error"]} if "error" in e else {})})
    return rows


def markdown(summary: dict) -> str:
    fit = summary["fit"]
    L = [f"# Calibration and validation on `{summary['data_dir']}`", "",
         f"Generated by `infilljoint validate` on {summary['date']} ({summary['seconds']:.0f} s).", "",
         "## Fitted parameters (beside Table 2)", "",
         "| parameter | fitted | ± 1 std | Table 2 | status |", "|---|---|---|---|---|"]
    for k, v in fit["parameters"].items():
        u = fit["uncertainty"].get(k)
        st = "held" if k not in fit["free"] else (
            "not determined: " + fit["diagnosis"].get(k, "") if k in fit["undetermined"] else
            ("weak: " + fit["diagnosis"].get(k, "") if k in fit["weak"] else "fitted"))
        L.append(f"| {k} | {v:.4g} | {_fmt(u) if k in fit['free'] else ''} | {TABLE2[k]:.4g} | {st} |")
    if fit.get("phi_law"):
        L += ["", f"Log phi law: dphi_deg = {fit['phi_law']['dphi_deg']:.4g} deg per decade of sigma/sigma_ref."]
    if summary.get("fit_log"):
        fl = summary["fit_log"]
        L += ["", f"With the log phi law: phi_deg = {fl['parameters']['phi_deg']:.4g}, "
                  f"dphi_deg = {fl['phi_law']['dphi_deg']:.4g} deg per decade of sigma/sigma_ref."]
    L += ["", "## Calibration residuals (normalised RMS per path)", "", "| path | kind | RMS |", "|---|---|---|"]
    kinds = {p["name"]: p["kind"] for p in fit["paths"]}
    for k, v in fit["residuals"].items():
        L.append(f"| {Path(k).name} | {kinds.get(k, '')} | {_fmt(v, '.4f')} |")
    primary = "log phi law" if summary.get("phi_law") == "log" else "constant phi (the paper)"
    for label, key in ((primary, "validation"), ("log phi law", "validation_log")):
        if not summary.get(key):
            continue
        L += ["", f"## Validation, {label}: RMS error / range of the data, no fitting", "",
              "| path | kind | sigma0 (MPa) | K (MPa/mm) | tau | u or sigma | worst |", "|---|---|---|---|---|---|---|"]
        for r in summary[key]:
            other = r.get("rms_u", r.get("rms_sigma"))
            L.append(f"| {r['path']} | {r['kind']} | {r['sigma0']:.3g} | {r['K']:.3g} | {_fmt(r.get('rms_tau'), '.4f')} | "
                     f"{_fmt(other, '.4f')} | {_fmt(r['worst'], '.4f')} |")
        w = summary[key + "_worst"]
        L.append("")
        L.append(f"Worst normalised RMS over the validation paths: **{_fmt(w, '.4f')}** "
                 f"(goal {GOAL_RMS}: {'met' if math.isfinite(w) and w <= GOAL_RMS else 'not met'}).")
    L += ["", "## This data vs the paper's DEM", "", "| quantity | paper DEM | this data | calibrated relation |",
          "|---|---|---|---|"]
    for r in summary["dem_vs_paper"]["rows"]:
        L.append(f"| {r['quantity']} | {_fmt(r['paper'])} | {_fmt(r['data'])} | {_fmt(r['relation'])} |")
    if summary["dem_vs_paper"].get("scaling"):
        L += ["", f"Lengths: {summary['dem_vs_paper']['scaling']}."]
    feats = summary["dem_vs_paper"].get("cnd") or []
    if feats:
        L += ["", "Per CND path: " + "; ".join(
            f"sigma0 {f['sigma0']:g}: N_gamma0 {f['N_gamma0']:.3g}, G_gamma0 {f['G_gamma0']:.3g}, "
            f"phi_c {f['phi_c_deg']:.3g} deg" for f in feats) + "."]
    L += ["", "## Figures", ""] + [f"![{Path(f).stem}]({Path(f).name})" for f in summary["figures"]]
    return "\n".join(L) + "\n"


def run_validation(data_dir, out, *, cnl_calibration=None, phi_law="both", free=None, hold=None,
                   fix_constants=True, tol=1e-6, max_points=60, figures=True) -> dict:
    """Calibrate on the calibration legs of data_dir, predict the validation
    legs, compare with the paper's DEM, write figures, JSON and Markdown to
    `out`. phi_law: "constant" (the paper), "log", or "both" (both fitted and
    reported; the constant law is the primary result and draws the figures).
    Keys of the summary: fit/report/validation/validation_worst for the
    primary law, fit_log/report_log/validation_log/validation_log_worst for
    the log law when "both"."""
    if phi_law not in ("constant", "log", "both"):
        raise ValueError(f"phi_law must be constant, log or both, got {phi_law!r}")
    t0 = time.time()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = load_dataset(data_dir)
    cal, val = split(paths, cnl_calibration)
    kw = dict(free=free, hold=hold, fix_constants=fix_constants, tol=tol, max_points=max_points)

    def one(law, start=None):
        extra = {} if start is None else {"start": start}
        fit = calibrate(cnd=cal["cnd"], ctd=cal["ctd"], cnl=cal["cnl"], phi_law=law, **kw, **extra)
        pred = predict(fit.parameters, val, tol=tol, phi_law=fit.phi_law)
        table = validation_table(pred)
        ws = [r["worst"] for r in table]
        # a path the relation could not replay counts as a failure (inf)
        worst = max((w if math.isfinite(w) else float("inf")) for w in ws) if ws else float("nan")
        return fit, pred, table, worst

    laws = {"constant": [None], "log": ["log"], "both": [None, "log"]}[phi_law]
    fit, pred, table, worst = one(laws[0])
    summary = {"data_dir": str(data_dir), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
               "phi_law": "log" if laws[0] else "constant",
               "calibration_paths": {k: [Path(p.name).name for p in v] for k, v in cal.items()},
               "validation_paths": [Path(p.name).name for p in val],
               "fit": fit.to_dict(), "report": fit.report(),
               "validation": table, "validation_worst": worst}
    if len(laws) > 1:
        # warm start from the constant-phi fit (dphi_deg = 0 is that fit), plus the phi multistart
        fit_log, _pred_log, table_log, worst_log = one("log", start=fit.parameters.to_dict())
        summary.update(fit_log=fit_log.to_dict(), report_log=fit_log.report(), validation_log=table_log,
                       validation_log_worst=worst_log)
    summary["dem_vs_paper"] = dem_vs_paper(paths, fit)
    summary["dem_vs_paper"]["scaling"] = _scaling_note(data_dir)
    summary["figures"] = _figures(fit, cal, pred, out, tol) if figures else []
    summary["seconds"] = time.time() - t0
    (out / "validation.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    (out / "validation.md").write_text(markdown(summary))
    fit.to_json(out / "calibration.json")
    return summary


def _scaling_note(data_dir) -> str:
    """How the data's lengths relate to the paper's (from metadata.json)."""
    m = Path(data_dir) / "metadata.json"
    if not m.exists():
        return ("no metadata.json: lengths compared unscaled (the paper gives neither its gouge thickness "
                "nor its grain sizes)")
    try:
        meta = json.loads(m.read_text())
    except ValueError:
        return "metadata.json unreadable: lengths compared unscaled"
    parts = []
    ls = meta.get("length_scale")
    if isinstance(ls, dict):
        parts.append(f"length scale factor {ls.get('factor', float('nan')):.4g} ({ls.get('rule', '')})")
    H = (meta.get("sample") or {}).get("gouge_thickness_m")
    if H:
        parts.append(f"gouge thickness {float(H) * 1e3:.3g} mm")
    units = (meta.get("units") or {}).get("csv")
    if units:
        parts.append(f"CSV units: {units}")
    return "; ".join(parts) or "metadata.json gives no length scale: lengths compared unscaled"


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return str(o)


# ---------------------------------------------------------------- synthetic

def synthetic_dataset(out, p=None, *, noise=0.01, seed=0, points=60, gamma_end=5.0, dphi_deg=0.0) -> Path:
    """Writes a data folder in the DEM deck's layout (CSV legs + index.json)
    from the relation itself with parameters p (default: Table 2 perturbed)
    plus Gaussian noise of `noise` x the range of tau and sigma (and u) on
    each leg (first rows exact). Same paths as issue 4 asks of the deck.
    dphi_deg != 0 generates the data with the log phi law of
    infilljoint.calibration (phi falling by dphi_deg per decade of sigma)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if p is None:
        p = _core.Parameters(N_gamma0=2.7, N_gamma_dil=3.1, G_gamma0=4.1, G_gammaf=1.1, N_u0=21.0, N_uf=7.0,
                             G_u_max_plus=4.2, G_u_max_minus=16.0, phi_deg=30.0, phi_c_deg=11.0)
    law = {"kind": "log", "dphi_deg": float(dphi_deg)} if dphi_deg else None
    rng = np.random.default_rng(seed)
    index = []

    def run(legs, start=None, n=points):
        """Legs driven from start; with the log law every leg is replayed on
        the constant law's control grid. Returns a list of per-leg row dicts."""
        legs = list(legs) if isinstance(legs, (list, tuple)) else [legs]
        j = start or _core.Joint(p)
        res = []
        for leg in legs:
            r = drive(p, leg, start=j, points=n)
            rows = {k: np.array(getattr(r, k), float) for k in ("gamma", "u", "tau", "sigma")}
            if law:
                kind = {CTD: "CTD", CND: "CND", CNL: "CNL", CNS: "CNS"}[type(leg)]
                K = getattr(leg, "stiffness", 0.0)
                pd = PathData("gen", kind, rows["gamma"], rows["u"], rows["tau"], rows["sigma"], K)
                rows = replay(p, pd, tol=1e-8, phi_law=law)
            res.append(rows)
            t = math.tan(math.radians(p.phi_deg)) * rows["sigma"][-1]
            j = _core.Joint(p, tau=min(rows["tau"][-1], t), sigma=rows["sigma"][-1], u=rows["u"][-1],
                            gamma=rows["gamma"][-1])
        return res

    def put(name, kind, d, sigma0, K=0.0, history="virgin"):
        d = {k: np.array(v, float) for k, v in d.items()}
        for k in ("tau", "sigma", "u"):
            if (kind == "CTD" and k == "u") or (kind == "CND" and k == "u"):
                continue
            e = noise * max(np.ptp(d[k]), 1e-12) * rng.standard_normal(len(d[k]))
            e[0] = 0.0
            d[k] = d[k] + e
        d["sigma"] = np.maximum(d["sigma"], 0.0)
        write_path(out / name, d["gamma"], d["u"], d["tau"], d["sigma"])
        index.append({"file": name, "kind": kind, "sigma0": sigma0, "K": K, "history": history})

    def at(s):
        return run(CTD(sigma=s), n=20)[-1]

    def joint(rows):
        t = math.tan(math.radians(p.phi_deg)) * rows["sigma"][-1]
        return _core.Joint(p, tau=min(rows["tau"][-1], t), sigma=rows["sigma"][-1], u=rows["u"][-1],
                           gamma=rows["gamma"][-1])

    a, b = run([CTD(sigma=20.0), CTD(sigma=0.2)])
    put("ctd_virgin_load.csv", "CTD", a, 0.0)
    put("ctd_virgin_unload.csv", "CTD", b, 20.0, history="virgin CTD to 20 MPa")
    for s in (1.0, 5.0, 10.0, 20.0):
        j = joint(at(s))
        put(f"cnd_{s:g}MPa.csv", "CND", run(CND(gamma=gamma_end), j)[0], s, history=f"virgin CTD to {s:g} MPa")
        put(f"cnl_{s:g}MPa.csv", "CNL", run(CNL(gamma=gamma_end), j)[0], s, history=f"virgin CTD to {s:g} MPa")
    j5 = joint(at(5.0))
    for K in (2.0, 10.0, 50.0):
        put(f"cns_5MPa_K{K:g}.csv", "CNS", run(CNS(gamma=gamma_end, stiffness=K), j5)[0], 5.0, K=K,
            history="virgin CTD to 5 MPa")
    for g0 in (0.5, 1.0, 2.0, 4.0):
        j = joint(run(CNL(gamma=g0), j5, n=20)[0])
        a, b = run([CTD(sigma=1.0), CTD(sigma=10.0)], j)
        put(f"ctd_after_cnl5_g{g0:g}_unload.csv", "CTD", a, float(a["sigma"][0]),
            history=f"CNL at 5 MPa to gamma {g0:g} mm")
        put(f"ctd_after_cnl5_g{g0:g}_reload.csv", "CTD", b, float(b["sigma"][0]),
            history=f"CNL at 5 MPa to gamma {g0:g} mm, CTD unloading to 1 MPa")
    a, b = run([CND(gamma=1.0), CTD(sigma=15.0)], j5, n=20)
    c = run(CTD(sigma=2.0), joint(b))[0]
    put("ctd_after_cnd5_g1_ctd15_unload.csv", "CTD", c, float(c["sigma"][0]),
        history="CND from 5 MPa to gamma 1 mm, CTD to 15 MPa")
    (out / "index.json").write_text(json.dumps({"source": "synthetic: the relation itself plus noise",
                                                "parameters": p.to_dict(), "dphi_deg": dphi_deg,
                                                "noise": noise, "seed": seed, "files": index}, indent=2))
    return out


# ---------------------------------------------------------------------- CLI

def main_validate(argv=None) -> int:
    """`infilljoint validate DATA_DIR --out DIR`: calibrate, predict the
    validation legs, figures and tables."""
    ap = argparse.ArgumentParser(prog="infilljoint validate", description=main_validate.__doc__)
    ap.add_argument("data_dir", nargs="?", default="data/dem")
    ap.add_argument("--out", default="out/validation")
    ap.add_argument("--cnl-calibration", default=None,
                    help="sigma0 values (comma separated) of the CNL shears used for calibration "
                         "(default: lowest and highest); the others are validation paths")
    ap.add_argument("--phi-law", choices=("constant", "log", "both"), default="both")
    ap.add_argument("--free", default=None, help="comma-separated parameters to fit (default: Table 2 without sigma_ref)")
    ap.add_argument("--hold", default=None, help="comma-separated parameters to hold at their start value")
    ap.add_argument("--free-constants", action="store_true", help="also fit 3.5, 2.7, 20 and 1/3")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--max-points", type=int, default=60)
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--synthetic", action="store_true",
                    help="first write a synthetic data folder (the relation plus noise) into DATA_DIR")
    a = ap.parse_args(argv)
    try:
        if a.synthetic:
            synthetic_dataset(a.data_dir)
        cc = [float(s) for s in a.cnl_calibration.split(",")] if a.cnl_calibration else None
        s = run_validation(a.data_dir, a.out, cnl_calibration=cc, phi_law=a.phi_law,
                           free=a.free.split(",") if a.free else None,
                           hold=a.hold.split(",") if a.hold else None, fix_constants=not a.free_constants,
                           tol=a.tol, max_points=a.max_points, figures=not a.no_figures)
    except (ValueError, OSError) as e:
        print(f"infilljoint validate: error: {e}", file=sys.stderr)
        return 2
    print(s["report"])
    print()
    md = markdown(s)
    i, j = md.find("## Validation"), md.find("## This data")
    print(md[i:j] if i >= 0 else "no validation paths")
    print(f"worst normalised RMS over validation paths: {_fmt(s['validation_worst'], '.4f')} (goal {GOAL_RMS})")
    if s.get("validation_log"):
        print(f"with the log phi law: {_fmt(s['validation_log_worst'], '.4f')}")
    print(f"written: {Path(a.out) / 'validation.md'}, validation.json, calibration.json, {len(s['figures'])} figures")
    return 0
