"""Validation of the calibrated relation on paths it was not fitted to.

`run_validation(data_dir, out)`:
1. reads a data folder (CSV legs in the contract layout and an index.json
   giving each file's kind CTD/CND/CNL/CNS, sigma0, K, history),
2. calibrates on the CND and CTD legs and on part of the CNL shears (by
   default the lowest and the highest sigma0, as the paper's Fig. 8 reads the
   friction angle from two CNL shears); the extended relation also on a CND
   shear reversal (reversal_cnd_*, its stretches as CND legs) where the
   folder has one,
3. predicts the other CNL shears and every CNS shear with the calibrated
   parameters, no further fitting, and reports per path the RMS error of
   tau(gamma) and u(gamma) (CNL) or tau(gamma) and sigma(gamma) (CNS),
   normalised by the range of the data quantity over the path,
4. compares the data with the paper's DEM (virgin CTD sigma at u = 0.07,
   0.21, 0.35, 0.58 mm; macroscopic friction angle; contractant-dilatant
   transition angle; initial CND slopes; no peak under CNL),
5. draws Figs. 14-17 in the paper's style (data solid, relation dotted),
6. predicts the CNL and CNS shear reversal legs (never fitted) like the
   other validation legs, and measures on each the reversal figures of the
   data and of every model (infilljoint.reversal), drawn in Fig. 18.

Loading the folder is infilljoint.data, the features compared with the
paper infilljoint.features, synthetic folders infilljoint.synthetic.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from . import features as F
from . import reversal as R
from .calibration import EXTENSIONS, TABLE2, CalibrationResult, calibrate
from .coulomb import CoulombSlip, fit_coulomb, replay_coulomb
from .data import PathData, load_dataset, normalized_rms, sigma0_of
from .dataset import Dataset
from .outputs import Refusal, atomic_output, staged
from .replay import replay
from .spread import validation_spread

GOAL_RMS = 0.10
FIGURES = ("fig14_cnd_calibration.png", "fig15_ctd_calibration.png", "fig16_cnl_validation.png",
           "fig17_cns_validation.png", "fig18_reversal_validation.png")


def output_files(out, figures: bool = True) -> list:
    """Every file run_validation writes into out."""
    out = Path(out)
    return [out / f for f in ("validation.json", "validation.md", "calibration.json")
            + (FIGURES if figures else ())]


def _is_primary_shear(p: PathData) -> bool:
    """A CNL/CNS shear from an unsheared (gamma = 0, tau = 0) state: the paper's validation paths."""
    return F.is_unsheared(p.tau[0], p.sigma[0])


def split(paths: list, cnl_calibration=None) -> tuple:
    """(calibration dict cnd/ctd/cnl, validation list). CNL shears whose
    sigma0 is in cnl_calibration (default: the lowest and the highest sigma0
    of the unsheared-start CNL shears; only the highest if there are two; none
    if one) go to calibration, all other CNL legs at other sigma0 and every
    CNS leg to validation. CNL legs that start from a sheared state (partial
    shears before a CTD) go with their sigma0."""
    cnl = [p for p in paths if p.kind == "CNL"]
    levels = sorted({round(sigma0_of(p), 3) for p in cnl if _is_primary_shear(p)})
    if cnl_calibration is None:
        cal_levels = set(levels[:1] + levels[-1:]) if len(levels) >= 3 else set(levels[-1:]) if len(levels) == 2 else set()
    else:
        cal_levels = {round(float(s), 3) for s in cnl_calibration}
    near = lambda s: any(abs(s - c) <= 0.05 * max(c, 0.1) for c in cal_levels)
    cal = {"cnd": [p for p in paths if p.kind == "CND"], "ctd": [p for p in paths if p.kind == "CTD"],
           "cnl": [p for p in cnl if near(sigma0_of(p))]}
    val = [p for p in cnl if not near(sigma0_of(p))] + [p for p in paths if p.kind == "CNS"]
    return cal, val


# --------------------------------------------------------------- validation

def predict(parameters, paths, tol=1e-6, max_points=400) -> dict:
    """Per path: the prediction (no fitting) of the relation (parameters: an
    ij.Parameters) or of the Coulomb-slip joint (a coulomb.CoulombSlip) and
    the normalised RMS errors. Returns name -> {"kind", "sigma0", "K",
    "rms": {q: e}, "worst", "data": PathData, "pred": arrays}."""
    out = {}
    for p in paths:
        ps = p.subsample(max_points)
        entry = {"kind": p.kind, "sigma0": sigma0_of(p), "K": p.stiffness, "data": ps}
        try:
            pr = (replay_coulomb(parameters, ps) if isinstance(parameters, CoulombSlip)
                  else replay(parameters, ps, tol=tol))
            entry["pred"] = pr
            entry["rms"] = normalized_rms(ps, pr)
            entry["worst"] = max(v for v in entry["rms"].values() if math.isfinite(v))
        except (ValueError, RuntimeError) as e:
            entry["pred"], entry["rms"], entry["worst"], entry["error"] = None, {}, float("nan"), str(e)
        out[p.name] = entry
    return out


# ------------------------------------------------------- shear reversal

def reversal_text(summary: dict, markdown_table: bool = True) -> list:
    """The reversal figures of each reversal leg (reversal.compare), the
    data beside each model validated, as Markdown (or plain text) lines;
    [] without reversal legs.

    Parameters
    ----------
    summary : dict
        run_validation's summary.
    markdown_table : bool
        Markdown tables, else aligned text.

    Returns
    -------
    list of str

    Examples
    --------
    >>> print("\n".join(reversal_text(run_validation("ens", "out"))))   # doctest: +SKIP
    """
    if not summary.get("reversal"):
        return []
    cols = [("data", "data")] + [(k, k) for k, _ in MODELS if summary.get("validation_" + k)]
    return [f"s: the gamma distance travelled from the turn; slopes: least-squares lines over {R.WINDOW:g} mm "
            "(infilljoint.reversal)", ""] + R.table_lines(summary["reversal"], cols, markdown_table)


# -------------------------------------------------------- DEM vs the paper

def dem_vs_paper(paths: list, fit: CalibrationResult | None = None) -> dict:
    """The comparison table of the data folder with the paper's DEM."""
    P = F.PAPER_DEM
    rows = []
    v = next((p for p in paths if F.is_virgin_ctd_loading(p)), None)
    exact = fit is not None and abs(fit.parameters.normal_exponent - 1 / 3) < 1e-12
    for u, s_paper in zip(P["ctd_u_mm"], P["ctd_sigma_MPa"]):
        s = float(np.interp(u, v.u - v.u[0], v.sigma)) if v is not None and (v.u[-1] - v.u[0]) >= u else float("nan")
        rel = float(F.virgin_ctd_sigma(fit.parameters.N_u0, fit.parameters.sigma_ref, u)) if exact else float("nan")
        rows.append({"quantity": f"virgin CTD sigma at u = {u} mm (MPa)", "paper": s_paper, "data": s, "relation": rel})
    cnl = [p for p in paths if p.kind == "CNL" and _is_primary_shear(p) and p.gamma[-1] > p.gamma[0]]
    phim = [F.phi_m_max_deg(p.tau[1:], p.sigma[1:]) for p in cnl]
    rows.append({"quantity": "macroscopic friction angle phi, max mobilised on CNL (deg)", "paper": P["phi_deg"],
                 "data": max(phim) if phim else float("nan"),
                 "relation": fit.parameters.phi_deg if fit else float("nan")})
    feats = []
    for p in paths:
        f = F.cnd_features(p.gamma, p.tau, p.sigma) if p.kind == "CND" else None
        if f and f["contractant"]:
            feats.append(dict(f, sigma0=sigma0_of(p)))

    def med(k):
        return float(np.median([f[k] for f in feats])) if feats else float("nan")

    rows.append({"quantity": "contractant-dilatant transition angle phi_c, at min sigma on CND (deg)",
                 "paper": P["phi_c_deg"], "data": med("phi_c_deg"),
                 "relation": fit.parameters.phi_c_deg if fit else float("nan")})
    rows.append({"quantity": "initial CND slope N_gamma0 = -dsigma/dgamma, contractant part (MPa/mm)",
                 "paper": P["N_gamma0"], "data": med("N_gamma0"),
                 "relation": fit.parameters.N_gamma0 if fit else float("nan")})
    rows.append({"quantity": "initial CND slope G_gamma0 = dtau/dgamma (MPa/mm)", "paper": P["G_gamma0"],
                 "data": med("G_gamma0"), "relation": fit.parameters.G_gamma0 if fit else float("nan")})
    peaks = []
    for p in cnl:
        e = {"sigma0": sigma0_of(p), "tau_max_over_tau_end": F.peak_ratio(p.tau)}
        if fit is not None:
            try:
                e["relation"] = F.peak_ratio(replay(fit.parameters, p.subsample(200))["tau"])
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

def _figures(fit, cal, val_pred, out: Path, tol, others=None) -> list:
    """Figs. 14-18 for `fit` (calibration legs and the predictions
    val_pred; Fig. 18 the shear reversal legs); others: {model: predictions} of further models (the
    Coulomb-slip joint, the paper's relation), in their line styles
    (figures.STYLE). A figure without legs is not drawn."""
    from .figures import draw_kind, draw_reversal, leg_label

    def rep(p):
        ps = p.subsample(300)
        try:
            return ps, replay(fit.parameters, ps, tol=tol)
        except (ValueError, RuntimeError):
            return ps, None

    def cal_entries(legs, note=""):
        out_ = []
        for p in sorted(legs, key=sigma0_of):
            ps, pr = rep(p)
            out_.append({"data": ps, "label": leg_label(p, note), "preds": {"fitted relation": pr}})
        return out_

    def val_entries(keep):
        rms = {n: ", ".join(f"{q} {v:.3f}" for q, v in e["rms"].items()) for n, e in val_pred.items()}
        return [dict(x, label=leg_label(x["data"], f"validation, RMS {rms[x['data'].name]}"))
                for x in _val_entries_of(val_pred, others, keep)]

    def of_kind(kind):
        return val_entries(lambda e: e["kind"] == kind and not e["data"].turns)

    models = ", ".join(["fitted relation"] + list(others or {}))
    figs = [
        ("CND", cal_entries(cal["cnd"]), FIGURES[0], "CND calibration legs: data and the fitted relation"),
        ("CTD", cal_entries(cal["ctd"]), FIGURES[1], "CTD calibration legs: data and the fitted relation"),
        ("CNL", cal_entries([p for p in cal["cnl"] if _is_primary_shear(p)], "calibration") + of_kind("CNL"),
         FIGURES[2],
         f"CNL shears, calibration and validation (no fitting): data and {models}"),
        ("CNS", cal_entries(cal.get("cns", []), "calibration") + of_kind("CNS"), FIGURES[3],
         f"CNS shears, validation (no fitting): data and {models}"),
    ]
    files = []
    for kind, entries, name, title in figs:
        f = draw_kind(kind, entries, fit.parameters, out / name, title)
        if f:
            files.append(f)
    f = draw_reversal(val_entries(lambda e: bool(e["data"].turns)), out / FIGURES[4],
                      f"Shear reversal legs, validation (no fitting): data and {models}")
    return files + ([f] if f else [])


def _val_entries_of(val_pred: dict, others, keep) -> list:
    """Figure entries of the validation legs `keep` selects, sorted by sigma0 and K."""
    out = []
    for name, e in sorted(val_pred.items(), key=lambda kv: (kv[1]["sigma0"], kv[1]["K"])):
        if keep(e):
            preds = {"fitted relation": e["pred"]}
            preds.update({m: po.get(name, {}).get("pred") for m, po in (others or {}).items()})
            out.append({"data": e["data"], "preds": preds})
    return out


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


MODELS = (("paper", "the paper's relation"), ("extended", "extended relation"), ("coulomb", "Coulomb-slip joint"))


def comparison_table(summary: dict) -> list:
    """Per validation leg and quantity: the normalised RMS of each model
    (paper, extended if fitted, Coulomb-slip) side by side."""
    rows = []
    tables = {k: {r["path"]: r for r in summary.get("validation_" + k) or []} for k, _ in MODELS}
    for r in summary["validation_paper"]:
        for q in ("tau", "u", "sigma"):
            if f"rms_{q}" not in r:
                continue
            row = {"path": r["path"], "kind": r["kind"], "sigma0": r["sigma0"], "K": r["K"], "quantity": q}
            for k, _ in MODELS:
                if tables[k]:
                    row[k] = tables[k].get(r["path"], {}).get(f"rms_{q}", float("nan"))
            _spread_columns(row, summary.get("spread"), [k for k, _ in MODELS if tables[k]])
            rows.append(row)
    return rows


def _spread_columns(row: dict, spread: dict | None, models: list) -> None:
    """row["spread"]: the seed spread of its leg and quantity (spread.validation_spread);
    row["ratio_<model>"]: that model's error / the spread; None where either is not
    known. Nothing is added when the spread is not known at all."""
    if not spread or not spread.get("known"):
        return
    sp = spread["legs"].get(row["path"], {}).get(row["quantity"])
    row["spread"] = sp
    for k in models:
        e = row[k]
        row["ratio_" + k] = e / sp if sp and e is not None and math.isfinite(e) else None


def spread_text(summary: dict) -> list:
    """The seed spread's lines below the comparison table: how it was measured and, per
    model, the worst error / spread and the rows within the spread; or one line saying
    it is not known.

    Parameters
    ----------
    summary : dict
        run_validation's summary.

    Returns
    -------
    list of str

    Examples
    --------
    >>> print("\n".join(spread_text(run_validation("ens", "out"))))   # doctest: +SKIP
    """
    sp = summary.get("spread") or {}
    if not sp.get("known"):
        return ["seed spread: " + sp.get("why", "not known")]
    rows = comparison_table(summary)
    L = [f"seed spread: {sp['source']}"]
    for k, lab in MODELS:
        rs = [r for r in rows if r.get("ratio_" + k) is not None]
        if not rs:
            continue
        w = max(rs, key=lambda r: r["ratio_" + k])
        L.append(f"{lab}: worst error / seed spread {w['ratio_' + k]:.2f} ({w['path']}, {w['quantity']}); "
                 f"within the spread (<= 1) on {sum(r['ratio_' + k] <= 1.0 for r in rs)} of {len(rs)}")
    missing = sorted({r["path"] for r in rows if r.get("spread") is None})
    if missing:
        L.append("seed spread not known for " + ", ".join(missing) + f" ({sp['unknown_legs']})")
    return L


def comparison_text(summary: dict, markdown_table: bool = True) -> list:
    """The side-by-side table as Markdown (or plain text) lines, and the worst of each model."""
    cols = [(k, lab) for k, lab in MODELS if summary.get("validation_" + k)]
    rows = comparison_table(summary)
    # with a known seed spread: its column and each model's error / spread beside the errors
    cols += ([("spread", "seed spread")] + [("ratio_" + k, f"{k} / spread") for k, _ in cols]
             if (summary.get("spread") or {}).get("known") else [])
    if markdown_table:
        L = ["| path | kind | sigma0 (MPa) | K (MPa/mm) | quantity | " + " | ".join(l for _, l in cols) + " |",
             "|---|---|---|---|---|" + "---|" * len(cols)]
        for r in rows:
            L.append(f"| {r['path']} | {r['kind']} | {r['sigma0']:.3g} | {r['K']:.3g} | {r['quantity']} | " +
                     " | ".join(_fmt(r[k], ".4f") for k, _ in cols) + " |")
    else:
        heads = [k.replace("ratio_", "") + "/spread" if k.startswith("ratio_") else k for k, _ in cols]
        wid = [max(10, len(h)) for h in heads]
        L = [f"{'path':28s} {'quantity':8s} " + " ".join(f"{h:>{n}s}" for h, n in zip(heads, wid))]
        for r in rows:
            L.append(f"{r['path']:28s} {r['quantity']:8s} " + " ".join(
                f"{_fmt(r[k], '.4f'):>{n}s}" for (k, _), n in zip(cols, wid)))
    L.append("")
    models = [(k, lab) for k, lab in MODELS if summary.get("validation_" + k)]
    L.append("worst normalised RMS: " + ", ".join(
        f"{lab} {_fmt(summary['validation_' + k + '_worst'], '.4f')}" for k, lab in models) + f" (goal {GOAL_RMS})")
    # Markdown: one paragraph each
    L += [x for line in spread_text(summary) for x in ([""] if markdown_table else []) + [line]]
    return L


def _parameter_table(fit: dict) -> list:
    L = ["| parameter | fitted | ± 1 std | Table 2 | status |", "|---|---|---|---|---|"]
    for k, v in fit["parameters"].items():
        if not fit.get("extended") and k in EXTENSIONS:
            continue
        u = fit["uncertainty"].get(k)
        st = "held" if k not in fit["free"] else (
            "not determined: " + fit["diagnosis"].get(k, "") if k in fit["undetermined"] else
            ("weak: " + fit["diagnosis"].get(k, "") if k in fit["weak"] else "fitted"))
        L.append(f"| {k} | {v:.4g} | {_fmt(u) if k in fit['free'] else ''} | {TABLE2[k]:.4g} | {st} |")
    return L


def markdown(summary: dict) -> str:
    L = [f"# Calibration and validation on `{summary['data_dir']}`", "",
         f"Generated by `infilljoint validate{' --extended' if summary.get('fit_extended') else ''}` on "
         f"{summary['date']} ({summary['seconds']:.0f} s).", ""]
    fits = [("paper", "the paper's relation")] + ([("extended", "the extended relation")]
                                                  if summary.get("fit_extended") else [])
    for key, label in fits:
        fit = summary["fit" if key == "paper" else "fit_extended"]
        L += [f"## Fitted parameters, {label} (beside Table 2)", ""] + _parameter_table(fit) + [""]
    c = summary["coulomb"]
    L += ["## Coulomb-slip joint fitted to the same calibration legs", "",
          ", ".join(f"{k} = {v:.4g}" for k, v in c["parameters"].items()) +
          " (k_n = kn0 (sigma/sigma_ref)^en, k_s = ks, friction phi, dilation psi on the limit)", ""]
    L += ["## Calibration residuals (normalised RMS per path)", "",
          "| path | kind | " + " | ".join(lab for _, lab in fits) + " | Coulomb-slip |",
          "|---|---|" + "---|" * (len(fits) + 1)]
    # every model's calibration legs: the extended relation's include a CND reversal's stretches
    used = [summary[key] for key in ("fit", "fit_extended") if key in summary]
    kinds = {p["name"]: p["kind"] for f in used for p in f["paths"]}
    for k in dict.fromkeys(k for f in used for k in f["residuals"]):
        vals = [summary["fit" if key == "paper" else "fit_extended"]["residuals"].get(k) for key, _ in fits]
        vals.append(c["residuals"].get(k))
        L.append(f"| {Path(k).name} | {kinds.get(k, '')} | " + " | ".join(_fmt(v, ".4f") for v in vals) + " |")
    L += ["", "## Validation: RMS error / range of the data, no fitting, per leg and quantity", ""]
    L += comparison_text(summary)
    if summary.get("reversal"):
        L += ["", "## Shear reversal: the figures of each reversal leg, the data beside each model", ""]
        L += reversal_text(summary)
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


def _worst(table: list) -> float:
    ws = [r["worst"] for r in table]
    # a path the model could not replay counts as a failure (inf)
    return max((w if math.isfinite(w) else float("inf")) for w in ws) if ws else float("nan")


def _legs(data_dir, cnl_calibration, extended: bool, log) -> tuple:
    """The legs of data_dir as run_validation uses them: (monotonic legs, calibration legs by
    kind, validation legs, the reversal legs validated, the CND reversal's stretches that the
    extended relation also fits); `log` is told which legs are held out and which fitted."""
    paths = load_dataset(data_dir, reversal=True)
    rev = [p for p in paths if p.turns]        # shear reversals
    paths = [p for p in paths if not p.turns]
    cal, val = split(paths, cnl_calibration)
    # a CND reversal (its stretches as CND legs) is fitted by the extended relation only: its reversal
    # extensions are parameters only a step back reads, and with du = 0 the leg measures G_gamma^- and
    # N_gamma^- directly; the paper's relation and the Coulomb-slip joint have no such parameter (fitted
    # on it, their forward fit gives way: docs/notes/2026-12-24-four-seeds-reversal-stiffness.md).
    # The CNL and CNS reversals are validation legs, never fitted.
    rev_cal = [q for p in rev if p.kind == "CND" for q in p.stretches()]
    rev = [p for p in rev if p.kind != "CND"]
    val += rev
    if not val:
        raise Refusal(f"{data_dir}: no validation legs: every leg is a calibration leg (validation predicts CNL "
                      "shears at other sigma0 and CNS shears; see --cnl-calibration)")
    if log is not None:
        log("held out for validation (not fitted): " + ", ".join(Path(p.name).name for p in val))
        log("calibration legs: " + ", ".join(Path(p.name).name for k in ("cnd", "ctd", "cnl") for p in cal[k]))
        if rev_cal:
            log(("fitted by the extended relation only: " if extended else
                 "not used (only the extended relation, --extended, fits a CND reversal): ")
                + ", ".join(Path(p.name).name for p in rev_cal))
    return paths, cal, val, rev, rev_cal


def run_validation(data_dir, out, *, cnl_calibration=None, extended=False,  # noqa: PLR0913  (validate's options)
                   free=None, hold=None, fix_constants=True, tol=1e-6, max_points=60, figures=True, start=None,
                   log=None, spread_with=None) -> dict:
    """Calibrate on the calibration legs of data_dir, predict the validation
    legs, compare with the paper's DEM, write figures, JSON and Markdown to
    `out`. Models, side by side: the paper's relation (always), the extended
    relation (extended=True: fitted from the paper's optimum with the
    extensions freed) and the Coulomb-slip joint (always; coulomb.py), all
    fitted to the same calibration legs by the same least squares (the
    extended relation also to a CND reversal's stretches, for the parameters
    only a step back reads). The
    figures show the extended relation when fitted, else the paper's.
    Summary keys: fit/validation_paper, fit_extended/validation_extended,
    coulomb/validation_coulomb, each validation_*_worst, and comparison;
    `converged` is False if an optimizer did not converge. `log` (a
    callable taking a line) is told which legs are held out, before the fit.
    Raises Refusal when no leg is left for validation."""
    t0 = time.time()
    out = Path(out)
    paths, cal, val, rev, rev_cal = _legs(data_dir, cnl_calibration, extended, log)
    # the seed spread of each validation leg (spread_with: a second sample's folder) and its band
    spread = validation_spread(val, data_dir, spread_with)
    out.mkdir(parents=True, exist_ok=True)  # after the inputs are read: a refused input leaves nothing behind
    kw = dict(free=free, hold=hold, fix_constants=fix_constants, tol=tol, max_points=max_points)
    legs = cal["cnd"] + cal["ctd"] + cal["cnl"]

    def one(ext, start=None):
        extra = {} if start is None else {"start": start}
        fit = calibrate(data=Dataset(legs + (rev_cal if ext else [])), extended=ext, **kw, **extra)
        pred = predict(fit.parameters, val, tol=tol)
        table = validation_table(pred)
        return fit, pred, table

    fit, pred, table = one(False, start)
    summary = {"data_dir": str(data_dir), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
               "calibration_paths": {k: [Path(p.name).name for p in v] for k, v in cal.items()},
               "calibration_paths_extended": [Path(p.name).name for p in rev_cal] if extended else [],
               "validation_paths": [Path(p.name).name for p in val],
               "fit": fit.to_dict(), "report": fit.report(),
               "validation_paper": table, "validation_paper_worst": _worst(table), "converged": fit.success,
               "spread": spread}
    main_fit, main_pred = fit, pred
    if extended:
        fit_x, pred_x, table_x = one(True, start=fit.parameters.to_dict())
        summary.update(fit_extended=fit_x.to_dict(), report_extended=fit_x.report(), validation_extended=table_x,
                       validation_extended_worst=_worst(table_x), converged=fit.success and fit_x.success)
        main_fit, main_pred = fit_x, pred_x
    c, c_res = fit_coulomb(legs, max_points=max_points, sigma_ref=fit.parameters.sigma_ref)
    pred_c = predict(c, val)
    table_c = validation_table(pred_c)
    summary.update(coulomb={"parameters": c.to_dict(),
                            "residuals": {k: float(np.sqrt(np.mean([v ** 2 for v in q.values()])))
                                          for k, q in c_res.items()},
                            "residuals_by_quantity": c_res},
                   validation_coulomb=table_c, validation_coulomb_worst=_worst(table_c))
    others = ({"paper's relation": pred} if extended else {}) | {"Coulomb-slip joint": pred_c}
    models = {"paper": (fit.parameters, pred)} | ({"extended": (fit_x.parameters, pred_x)} if extended else {})
    # the reversal figures, each model also on the monotonic leg each reversal leg is read against
    twins = [t for t in paths if any(R.twin(p, paths) is t for p in rev)]
    summary["reversal"] = R.compare(rev, paths, {k: predict(m, twins, tol=tol) | pr for k, (m, pr) in (
        models | {"coulomb": (c, pred_c)}).items()}, data_dir, spread_with)
    summary["comparison"] = comparison_table(summary)
    summary["dem_vs_paper"] = dem_vs_paper(paths, main_fit)
    summary["dem_vs_paper"]["scaling"] = _scaling_note(data_dir)
    with staged():   # figures, tables and the fit appear together or not at all
        cal_main = dict(cal, cnd=cal["cnd"] + rev_cal) if extended else cal   # the legs main_fit was fitted to
        summary["figures"] = _figures(main_fit, cal_main, main_pred, out, tol, others) if figures else []
        summary["seconds"] = time.time() - t0
        with atomic_output(out / "validation.json") as tmp:
            tmp.write_text(json.dumps(summary, indent=2, default=_json_default))
        with atomic_output(out / "validation.md") as tmp:
            tmp.write_text(markdown(summary))
        main_fit.to_json(out / "calibration.json")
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
