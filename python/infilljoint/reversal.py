"""The figures of a shear reversal, measured the same way on any leg: the
DEM's (a reversal_* leg, its seed mean) or a model's prediction along it
(`measure`); `compare` gives them for the data and each model `validate`
fits, with the data's seed std, and `table_lines` prints them.

A reversal leg shears forward, back and forward again (the deck: gamma
0 -> 2 -> 1 -> 3 mm); its turning rows split it into stretches
(`data.reversal_stretches`). With s the gamma distance from the turn along
a stretch (mm, >= 0 whichever way gamma goes) and q the leg's normal
quantity (u for CNL, sigma for CND and CNS):

1. ``k_unload``: the shear unloading stiffness, -dtau/ds over the first
   WINDOW of the stretch back (MPa/mm; > 0 when tau falls);
2. ``normal_rate``: dq/ds over the same window at the turn (CNL: mm of u per
   mm back, > 0 closure; CND, CNS: MPa per mm back), and
   ``normal_rate_after_zero`` over the WINDOW after tau has crossed zero;
3. ``back_to_zero``: the s at which tau first reaches zero on the way back
   (None if it does not), ``x_back_end``: tau / sigma at the end of the
   stretch back (-tan(phi) on a joint sliding backwards);
4. ``k_reload``: dtau/ds over the first WINDOW of the reload (the stretch
   after the second turn), ``reload_gap``: tau on the reload where it passes
   the first turn's gamma minus tau at the first turn (0: it returns to
   where it left the monotonic curve), and with the monotonic leg of the
   same start and control, ``rejoin_tau`` / ``rejoin_<q>``: the mean of the
   reload minus that leg over the reload beyond the first turn's gamma (q
   as its change from each leg's first row).

Each slope is a least-squares line through the leg linearly interpolated
at WINDOW_POINTS points of the window, so that it reads a noisy DEM leg
and a model's smooth one alike and is exact on a straight stretch. The
signs assume a first stretch of increasing gamma (as the deck's); one that
starts backwards has tau's sign turned so that the figures read the same.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .data import REVERSAL_PREFIX, PathData

#: the window of the slopes at a turn and after tau crosses zero (mm of gamma travelled)
WINDOW = 0.1
WINDOW_POINTS = 21
#: the figures, in the order the tables print them
FIGURES = ("k_unload", "normal_rate", "back_to_zero", "normal_rate_after_zero", "x_back_end", "k_reload",
           "reload_gap")


def normal_quantity(kind: str) -> str:
    """The normal quantity a reversal leg of this kind responds with: u (CNL), sigma (CND, CNS)."""
    return "u" if kind == "CNL" else "sigma"


def _slope(s: np.ndarray, y: np.ndarray, start: float, window: float) -> float | None:
    """dy/ds of the least-squares line over [start, start + window] of one
    stretch (s increasing), the leg read by linear interpolation; None if
    the stretch does not reach start."""
    if len(s) < 2 or s[-1] <= start:
        return None
    x = np.linspace(start, min(start + window, float(s[-1])), WINDOW_POINTS)
    return float(np.polyfit(x - start, np.interp(x, s, y), 1)[0])


def _stretch(leg: dict, a: int, b: int) -> tuple:
    """Rows a..b: (s from row a, the leg's arrays on those rows)."""
    g = leg["gamma"][a:b + 1]
    return np.abs(g - g[0]), {k: v[a:b + 1] for k, v in leg.items()}


def measure(leg, kind: str | None = None, turns=None, monotonic=None, window: float = WINDOW) -> dict:
    """The reversal figures of one leg (the module's text).

    Parameters
    ----------
    leg : PathData or dict
        A reversal leg (PathData with its ``turns``) or a prediction along
        one (dict of arrays gamma, u, tau, sigma on the leg's rows).
    kind : str, optional
        CND, CNL or CNS; default the PathData's.
    turns : sequence of int, optional
        The turning rows; default the PathData's (a prediction along a leg
        has the leg's rows, so it takes the leg's turns).
    monotonic : PathData or dict, optional
        The monotonic leg of the same start and control (cnl_sigma05 for
        reversal_cnl_sigma05), or a model's prediction of it, for
        ``rejoin_*``.
    window : float
        The slopes' window (mm of gamma travelled).

    Returns
    -------
    dict
        Figure name -> value (None where the leg does not reach it: no
        second turn, tau never back to zero, a reload shorter than the first
        turn's gamma).

    Raises
    ------
    ValueError
        A leg without a turn, or turns outside its rows.

    Examples
    --------
    An elastic-perfectly-plastic joint (shear stiffness 10 MPa/mm, limit
    3 MPa at sigma 5 MPa) sheared 0 -> 2 -> 1 -> 3 mm:

    >>> from infilljoint.reversal import measure
    >>> g = np.concatenate([np.linspace(0, 2, 201), np.linspace(2, 1, 101)[1:], np.linspace(1, 3, 201)[1:]])
    >>> tau = np.concatenate([np.minimum(10 * g[:201], 3), np.maximum(3 - 10 * (2 - g[201:300]), -3),
    ...                       np.minimum(-3 + 10 * (g[300:] - 1), 3)])
    >>> f = measure({"gamma": g, "u": 0 * g, "tau": tau, "sigma": 5 + 0 * g}, "CND", turns=(200, 300))
    >>> print(f"{f['k_unload']:.3f} {f['back_to_zero']:.3f} {f['x_back_end']:.3f} {f['reload_gap']:.3f}")
    10.000 0.300 -0.600 0.000
    """
    kind = kind or leg.kind
    turns = tuple(leg.turns if turns is None else turns)
    arrays = {k: np.asarray(leg[k] if isinstance(leg, dict) else getattr(leg, k), float)
              for k in ("gamma", "u", "tau", "sigma")}
    n = len(arrays["gamma"])
    if not turns or not all(0 < t < n - 1 for t in turns) or list(turns) != sorted(set(turns)):
        raise ValueError(f"reversal figures: need turning rows inside the leg's {n} rows, got {turns}")
    d0 = math.copysign(1.0, arrays["gamma"][turns[0]] - arrays["gamma"][0])
    arrays["tau"] = d0 * arrays["tau"]           # tau as a forward shear reads it
    q = normal_quantity(kind)
    out = dict.fromkeys(FIGURES)
    t1, t2 = turns[0], (turns[1] if len(turns) > 1 else n - 1)
    s, back = _stretch(arrays, t1, t2)
    k = _slope(s, back["tau"], 0.0, window)
    out["k_unload"] = None if k is None else -k
    out["normal_rate"] = _slope(s, back[q], 0.0, window)
    below = np.flatnonzero(back["tau"] <= 0.0)
    if below.size and below[0] > 0:
        i = int(below[0])
        t_a, t_b = float(back["tau"][i - 1]), float(back["tau"][i])   # t_a > 0 >= t_b
        s0 = float(s[i - 1] + (s[i] - s[i - 1]) * t_a / (t_a - t_b))
        out["back_to_zero"] = s0
        out["normal_rate_after_zero"] = _slope(s, back[q], s0, window) if s[-1] >= s0 + window else None
    elif below.size:                              # tau <= 0 already at the turn
        out["back_to_zero"] = 0.0
    out["x_back_end"] = float(back["tau"][-1] / back["sigma"][-1]) if back["sigma"][-1] > 0 else None
    if len(turns) > 1:
        end = turns[2] if len(turns) > 2 else n - 1
        s, re = _stretch(arrays, t2, end)
        out["k_reload"] = _slope(s, re["tau"], 0.0, window)
        g_turn = arrays["gamma"][t1]
        past = d0 * (re["gamma"] - g_turn) >= 0.0
        if past.any():
            j = int(np.flatnonzero(past)[0])
            tau_at = (float(re["tau"][0]) if j == 0 else
                      float(np.interp(d0 * g_turn, d0 * re["gamma"][[j - 1, j]], re["tau"][[j - 1, j]])))
            out["reload_gap"] = tau_at - float(arrays["tau"][t1])
            if monotonic is not None:
                out.update(_rejoin(re, past, monotonic, q, d0, float(arrays[q][0])))
    return out


def _rejoin(re: dict, past: np.ndarray, monotonic, q: str, d0: float, q0: float) -> dict:
    """rejoin_tau, rejoin_<q>: mean of the reload minus the monotonic leg over
    the reload's rows past the first turn's gamma (inside the monotonic leg's
    range of gamma); None where none is. tau as it is (a strength); q as its
    change from each leg's own first row (q0 for the reversal leg), so that
    a monotonic leg of another sample, or a model's prediction of it, which
    starts from that leg's first row, is not off by the difference of the
    starts."""
    m = {k: np.asarray(monotonic[k] if isinstance(monotonic, dict) else getattr(monotonic, k), float)
         for k in ("gamma", "tau", q)}
    g = d0 * m["gamma"]
    order = np.argsort(g, kind="stable")
    inside = past & (d0 * re["gamma"] <= g.max())
    out = {}
    for k, sign, shift, mshift in (("tau", d0, 0.0, 0.0), (q, 1.0, q0, float(m[q][0]))):
        if not inside.any():
            out[f"rejoin_{k}"] = None
            continue
        ref = sign * np.interp(d0 * re["gamma"][inside], g[order], m[k][order] - mshift)
        out[f"rejoin_{k}"] = float(np.mean(re[k][inside] - shift - ref))
    return out


#: each figure's line in the tables: label, unit; {q} is the leg's normal quantity
LABELS = {
    "k_unload": ("unloading stiffness -dtau/ds, first {w} mm back", "MPa/mm"),
    "normal_rate": ("d{q}/ds at the turn, first {w} mm back", "{qu}/mm"),
    "back_to_zero": ("gamma travelled back to tau = 0", "mm"),
    "normal_rate_after_zero": ("d{q}/ds over {w} mm after tau = 0", "{qu}/mm"),
    "x_back_end": ("tau/sigma at the end of the way back", "-"),
    "k_reload": ("reload stiffness dtau/ds, first {w} mm", "MPa/mm"),
    "reload_gap": ("reload tau at the first turn's gamma - tau at the turn", "MPa"),
    "rejoin_tau": ("reload - monotonic leg, mean tau past the turn's gamma", "MPa"),
    "rejoin_{q}": ("reload - monotonic leg, mean {q} - {q}0 past the turn's gamma", "{qu}"),
}


def seed_std(values: list) -> dict:
    """Per figure, the sample standard deviation (ddof 1) of the figures of
    several seeds' legs (None where fewer than two seeds have it).

    Parameters
    ----------
    values : list of dict
        `measure` of each seed's leg.

    Returns
    -------
    dict

    Examples
    --------
    >>> from infilljoint.reversal import seed_std
    >>> seed_std([{"k_unload": 4.0, "back_to_zero": None}, {"k_unload": 6.0, "back_to_zero": 0.3}])
    {'k_unload': 1.4142135623730951, 'back_to_zero': None}
    """
    out = {}
    for k in values[0] if values else ():
        v = [f[k] for f in values if f.get(k) is not None]
        out[k] = float(np.std(v, ddof=1)) if len(v) >= 2 else None
    return out


def table_lines(reversal: dict, columns: list, markdown_table: bool = True) -> list:
    """The reversal figures of each leg, the data beside each model, as
    Markdown (or plain text) lines.

    Parameters
    ----------
    reversal : dict
        Leg file name -> {"kind", "monotonic", "figures": {column: measure
        or None}, "seed_std": seed_std or None, "spread_source"}.
    columns : list of (str, str)
        The columns (a key of "figures", its heading), the data first.

    Returns
    -------
    list of str

    Examples
    --------
    >>> from infilljoint.reversal import table_lines
    >>> figs = {"data": {"k_unload": 4.0}, "coulomb": {"k_unload": 10.0}}
    >>> for line in table_lines({"r.csv": {"kind": "CND", "monotonic": None, "figures": figs}},
    ...                         [("data", "data"), ("coulomb", "coulomb")], markdown_table=False):
    ...     print(line)
    r.csv (CND, no monotonic leg of the same start)
    figure                                                                  data   coulomb
    unloading stiffness -dtau/ds, first 0.1 mm back (MPa/mm)               4.000    10.000
    <BLANKLINE>
    """
    L = []
    for leg, r in reversal.items():
        q = normal_quantity(r["kind"])
        subst = {"q": q, "qu": "mm" if q == "u" else "MPa", "w": f"{WINDOW:g}"}
        cols = list(columns) + ([("seed_std", "data seed std")] if r.get("seed_std") else [])
        vals = dict(r["figures"], seed_std=r.get("seed_std"))
        keys = [k for k in list(FIGURES) + ["rejoin_tau", f"rejoin_{q}"]
                if any((vals.get(c) or {}).get(k) is not None for c, _ in cols)]
        mono = f", monotonic leg {r['monotonic']}" if r.get("monotonic") else ", no monotonic leg of the same start"
        L.append(f"{leg} ({r['kind']}{mono})" + (f"; seed std: {r['spread_source']}" if r.get("seed_std") else ""))
        heads = [h for _, h in cols]
        wid = [max(9, len(h)) for h in heads]
        labels = {k: "{} ({})".format(*(t.format(**subst) for t in LABELS.get(
            k, LABELS["rejoin_{q}"] if k.startswith("rejoin_") else (k, "")))) for k in keys}
        lw = max([66] + [len(x) for x in labels.values()])
        L += (["", "| figure | " + " | ".join(heads) + " |", "|---|" + "---|" * len(cols)] if markdown_table
              else [f"{'figure':{lw}s} " + " ".join(f"{h:>{n}s}" for h, n in zip(heads, wid))])
        for k in keys:
            cells = [_cell((vals.get(c) or {}).get(k)) for c, _ in cols]
            L.append(f"| {labels[k]} | " + " | ".join(cells) + " |" if markdown_table else
                     f"{labels[k]:{lw}s} " + " ".join(f"{x:>{n}s}" for x, n in zip(cells, wid)))
        L.append("")
    return L


def _cell(v) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{v:.3f}"


# ------------------------------------------------- validate's comparison

def twin(p: PathData, legs: list) -> PathData | None:
    """The monotonic leg of a reversal leg's start and control among `legs`:
    the one named as the reversal leg without ``reversal_`` (cnl_sigma05 for
    reversal_cnl_sigma05), None if there is none.

    Examples
    --------
    >>> from infilljoint.data import PathData
    >>> from infilljoint.reversal import twin
    >>> g = np.linspace(0.0, 1.0, 3)
    >>> legs = [PathData("d/cnl_sigma05.csv", "CNL", g, g, g, g)]
    >>> twin(PathData("d/reversal_cnl_sigma05.csv", "CNL", g, g, g, g), legs).name
    'd/cnl_sigma05.csv'
    """
    stem = Path(p.name).stem
    return next((q for q in legs if Path(q.name).stem == stem[len(REVERSAL_PREFIX) + 1:]), None)


def compare(rev: list, monotonic: list, preds: dict, data_dir, spread_with=None) -> dict:
    """The reversal figures (`measure`) of each reversal leg: of the data
    and of each model's prediction along it, each read against the
    monotonic leg of the same start and control (`twin`: the data's leg, or
    the model's prediction of it); with the data's seed std of each figure
    when the seeds are at hand (an ensemble folder's seedS/ folders, or
    `spread_with`'s leg).

    Parameters
    ----------
    rev : list of PathData
        The reversal legs (their ``turns``).
    monotonic : list of PathData
        The folder's other legs.
    preds : dict
        Column (a model) -> validation.predict's output on the reversal legs
        and on their twins.
    data_dir : Path
        The folder validated.
    spread_with : Path, optional
        A second sample's folder.

    Returns
    -------
    dict
        Leg file name -> {"kind", "monotonic" (file name or None),
        "figures": {"data" or a model: figures or None}, "seed_std",
        "spread_source"}.

    Examples
    --------
    >>> compare(rev, legs, {"paper": predict(fit.parameters, rev + twins)}, "ens")   # doctest: +SKIP
    """
    out = {}
    for p in rev:
        tw = twin(p, monotonic)
        figs = {"data": measure(p, monotonic=tw)}
        for k, pred in preds.items():
            e = pred[p.name]
            mono = pred[tw.name]["pred"] if tw is not None else None
            figs[k] = None if e["pred"] is None else measure(e["pred"], p.kind, e["data"].turns, mono)
        std, source = _figures_seed_std(p, tw, data_dir, spread_with)
        out[Path(p.name).name] = {"kind": p.kind, "monotonic": None if tw is None else Path(tw.name).name,
                                  "figures": figs, "seed_std": std, "spread_source": source}
    return out


def _figures_seed_std(p: PathData, twin, data_dir, spread_with) -> tuple:
    """(seed std of each figure, how it was measured), or (None, None): the
    seeds of an ensemble folder (its metadata's seeds, their seedS/ folders)
    or the two samples data_dir and spread_with."""
    from .data import load_path
    from .spread import ensemble_seeds

    d, name = Path(data_dir), Path(p.name).name
    seeds = ensemble_seeds(d)
    if spread_with is not None:
        folders, source = [Path(spread_with)], f"the two samples {d} and {spread_with}"
        figs = [measure(p, monotonic=twin)]
    elif seeds:
        folders, source, figs = [d / f"seed{s}" for s in seeds], f"the {len(seeds)} seeds' own legs", []
    else:
        return None, None
    for f in folders:
        if not (f / name).is_file():
            return None, None
        leg = load_path(f / name, p.kind, stiffness=p.stiffness, reversal=True)
        tf = f / f"{name[len(REVERSAL_PREFIX) + 1:]}"
        tw = load_path(tf, p.kind, stiffness=p.stiffness) if twin is not None and tf.is_file() else None
        figs.append(measure(leg, monotonic=tw))
    return seed_std(figs), source
