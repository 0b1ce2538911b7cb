"""Report-ready figures of measured legs beside model predictions, one
figure per kind of leg, the same conventions in every command
(`calibrate --out`, `validate`, `predict`): one colour per leg, one line
style per model in every figure (STYLE), legends rounded and with units,
no panel without a curve, and on every tau-sigma panel the friction line of
the fitted law (with the extensions, phi falls with sigma: the curve, not
one angle)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .data import sigma0_of
from .outputs import atomic_output

#: one line style per model, in every figure
STYLE = {"data": "-", "fitted relation": ":", "paper's relation": "-.", "Coulomb-slip joint": "--"}
#: opacity of the seed band (an ensemble's mean +- 1 std) behind a leg's data line
BAND_ALPHA = 0.2
#: the panels (x, y) of each kind of leg
PANELS = {
    "CND": (("gamma", "tau"), ("gamma", "sigma"), ("sigma", "tau")),
    "CTD": (("u", "sigma"), ("u", "tau")),
    "CNL": (("gamma", "tau"), ("gamma", "u")),
    "CNS": (("gamma", "tau"), ("gamma", "sigma"), ("sigma", "tau")),
}
AXIS = {"gamma": "gamma, shear displacement (mm)", "u": "u, normal displacement (mm, > 0 closure)",
        "distance": "gamma distance travelled (mm)",
        "tau": "tau, shear stress (MPa)", "sigma": "sigma, normal stress (MPa)"}
TITLE = {"CND": "CND (constant normal displacement)", "CTD": "CTD (normal loading, shear displacement held)",
         "CNL": "CNL (constant normal load)", "CNS": "CNS (constant normal stiffness)"}


def leg_label(p, note: str = "") -> str:
    """`stem: sigma0 X MPa[, K Y MPa/mm][, note]`, 3 significant digits; a
    reversal leg's stretch (`PathData.stretches`, NAME:k) as `stem stretch k`."""
    head, sep, k = str(p.name).rpartition(":")
    stem = f"{Path(head).stem} stretch {k}" if sep and k.isdigit() else Path(p.name).stem
    lab = f"{stem}: sigma0 {sigma0_of(p):.3g} MPa"
    if p.kind == "CNS":
        lab += f", K {p.stiffness:.3g} MPa/mm"
    return lab + (f", {note}" if note else "")


def draw_kind(kind: str, entries: list, parameters, path, title: str) -> str | None:
    """One figure of the legs of one kind.

    Parameters
    ----------
    kind : str
        CTD, CND, CNL or CNS (sets the panels).
    entries : list of dict
        Each ``{"data": PathData, "label": str, "preds": {model: dict of
        arrays or None}}``; model names are keys of STYLE.
    parameters : Parameters or None
        The fitted law whose friction line is drawn on tau-sigma panels.
    path : Path
        The PNG written.
    title : str
        Above the panels.

    Returns
    -------
    str or None
        The file written; None (nothing written) without entries.
    """
    if not entries:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from . import _core

    panels = PANELS[kind]
    ncol = min(3, len(entries))
    rows = -(-len(entries) // ncol)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.0 + 0.22 * rows), squeeze=False)
    axes = axes[0]
    colors = leg_colors(len(entries))
    models = []
    for i, e in enumerate(entries):
        c = colors[i % len(colors)]
        ps = e["data"]
        for ax, (x, y) in zip(axes, panels):
            _seed_band(ax, ps, x, y, c)
            ax.plot(getattr(ps, x), getattr(ps, y), STYLE["data"], color=c, lw=1.3,
                    label=e["label"] if ax is axes[0] else None)
            for m, pr in e.get("preds", {}).items():
                if pr is None:
                    continue
                if m not in models:
                    models.append(m)
                ax.plot(pr[x], pr[y], STYLE[m], color=c, lw=1.8 if m == "fitted relation" else 1.0)
    for ax, (x, y) in zip(axes, panels):
        ax.set(xlabel=AXIS[x], ylabel=AXIS[y])
        if (x, y) == ("sigma", "tau") and parameters is not None:
            s = np.linspace(0.0, max(ax.get_xlim()[1], 1e-3), 60)
            t = np.array([_core.friction_line(parameters, float(v), 0.0) * v for v in s])
            ax.plot(s, t, "k-", lw=0.7, alpha=0.6, label="friction line of the fit")
            ax.legend(fontsize=7, loc="lower right")
    handles = [Line2D([], [], color="k", ls=STYLE[m], lw=1.3) for m in ["data"] + models]
    bands = sorted({e["data"].spread.label for e in entries if getattr(e["data"], "spread", None) is not None})
    handles += [Patch(color="k", alpha=BAND_ALPHA, lw=0) for _ in bands]
    axes[0].legend(handles, ["data"] + models + [f"seed band: {b}" for b in bands], fontsize=7, loc="best",
                   title="line style")
    h, lab = axes[0].get_legend_handles_labels()  # the data lines, one per leg
    legs = [(hh, ll) for hh, ll in zip(h, lab) if ll in {e["label"] for e in entries}]
    fig.legend([hh for hh, _ in legs], [ll for _, ll in legs], loc="lower center", ncol=ncol, fontsize=7,
               frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0.0, min(0.5, (0.22 * rows + 0.1) / (4.0 + 0.22 * rows)), 1.0, 1.0))
    path = Path(path)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return str(path)


def _seed_band(ax, p, x: str, y: str, color) -> None:
    """The seeds' band of quantity y (p.spread) behind the leg's curve, on a
    panel whose x is the leg's control (gamma, or u for a CTD): there every
    row's band is at the row's own x."""
    if getattr(p, "spread", None) is None or y not in p.spread.band or x != ("u" if p.kind == "CTD" else "gamma"):
        return
    lo, hi = p.spread.band[y]
    ax.fill_between(getattr(p, x), lo, hi, color=color, alpha=BAND_ALPHA, lw=0, zorder=0)


def draw_reversal(entries: list, path, title: str) -> str | None:
    """One figure of the shear reversal legs, one row of panels per leg: tau
    and the leg's normal quantity (u for CNL, sigma for CND and CNS) against
    the gamma distance travelled, with the seed band behind the data, and
    tau against gamma (the loop).

    Parameters
    ----------
    entries : list of dict
        Each ``{"data": PathData (a reversal leg, its ``turns``), "label":
        str, "preds": {model: dict of arrays on the leg's rows, or None}}``;
        model names are keys of STYLE.
    path : Path
        The PNG written.
    title : str
        Above the panels.

    Returns
    -------
    str or None
        The file written; None (nothing written) without entries.

    Examples
    --------
    >>> draw_reversal([{"data": leg, "label": "reversal_cnl", "preds": {}}], "rev.png", "t")  # doctest: +SKIP
    'rev.png'
    """
    if not entries:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(len(entries), 3, figsize=(15.6, 3.6 * len(entries)), squeeze=False)
    colors = leg_colors(len(entries))
    models = []
    for row, e, c in zip(axes, entries, colors):
        ps = e["data"]
        q = "u" if ps.kind == "CNL" else "sigma"
        s = ps.distance
        for ax, (x, y) in zip(row, (("distance", "tau"), ("distance", q), ("gamma", "tau"))):
            xs = s if x == "distance" else ps.gamma
            if x == "distance" and ps.spread is not None and y in ps.spread.band:
                lo, hi = ps.spread.band[y]
                ax.fill_between(xs, lo, hi, color=c, alpha=BAND_ALPHA, lw=0, zorder=0)
            ax.plot(xs, getattr(ps, y), STYLE["data"], color=c, lw=1.3)
            for m, pr in e.get("preds", {}).items():
                if pr is None:
                    continue
                if m not in models:
                    models.append(m)
                ax.plot(xs if x == "distance" else pr["gamma"], pr[y], STYLE[m], color=c,
                        lw=1.8 if m == "fitted relation" else 1.0)
            for t in ps.turns if x == "distance" else ():
                ax.axvline(s[t], color="0.6", lw=0.6, ls=":")
            ax.set(xlabel=AXIS[x], ylabel=AXIS[y])
        row[0].set_title(e["label"], fontsize=8, loc="left")
    handles = [Line2D([], [], color="k", ls=STYLE[m], lw=1.3) for m in ["data"] + models]
    bands = sorted({e["data"].spread.label for e in entries if e["data"].spread is not None})
    handles += [Patch(color="k", alpha=BAND_ALPHA, lw=0) for _ in bands]
    axes[0][0].legend(handles, ["data"] + models + [f"seed band: {b}" for b in bands], fontsize=7, loc="best",
                      title="line style (dotted verticals: the turns)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.3 / (3.6 * len(entries))))
    path = Path(path)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return str(path)


def leg_colors(n: int) -> list:
    """n distinct colours: the default cycle up to 10 legs, tab20 up to 20, then a colormap."""
    import matplotlib.pyplot as plt

    if n <= 10:
        return plt.rcParams["axes.prop_cycle"].by_key()["color"][:max(n, 1)]
    cmap = plt.get_cmap("tab20" if n <= 20 else "viridis")
    return [cmap(i / (20 if n <= 20 else max(n - 1, 1))) for i in range(n)]


def draw_legs(legs: list, preds: dict, parameters, out, prefix: str, role: str) -> list:
    """One figure per kind present among `legs` (OUT/PREFIX_<kind>.png).

    Parameters
    ----------
    legs : list of PathData
        The legs (each is drawn subsampled as given).
    preds : dict
        model -> {leg name: dict of arrays or None}.
    parameters : Parameters
        The fitted law (friction line).
    out : Path
        Folder.
    prefix, role : str
        File name prefix; the word in the titles ("calibration", "prediction").

    Returns
    -------
    list of str
        The files written.
    """
    files = []
    for kind in PANELS:
        entries = [{"data": p, "label": leg_label(p), "preds": {m: d.get(p.name) for m, d in preds.items()}}
                   for p in sorted((q for q in legs if q.kind == kind), key=sigma0_of)]
        f = draw_kind(kind, entries, parameters, Path(out) / figure_name(prefix, kind),
                      f"{TITLE[kind]}, {role}: data and " + ", ".join(preds))
        if f:
            files.append(f)
    return files


def figure_name(prefix: str, kind: str) -> str:
    """The file name of the figure of one kind."""
    return f"{prefix}_{kind.lower()}.png"


def figure_files(out, prefix: str, kinds) -> list:
    """The figure files draw_legs writes for legs of these kinds."""
    return [Path(out) / figure_name(prefix, k) for k in PANELS if k in set(kinds)]
