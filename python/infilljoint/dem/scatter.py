"""Two DEM data folders leg by leg (`infilljoint dem check A --against B`).

The measure is the validation measure (RMS of the difference over the leg /
range of A's quantity, `data.normalized_rms`) with B's leg in place of a
relation's prediction (from A's start: B's control moved to start where A's
does), on the rows of A inside B's range of the control variable. Between two
samples of the same deck (another seed) it is the DEM's own scatter: a
relation calibrated on one sample cannot be expected to predict the other one
closer than that. Between two runs of one sample (an MPI run against a
serial one) the reference is the run's own rate check, the half-rate CNL
against the full-rate one in the same measure (`rate_check_noise`). No
compiled core."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..data import PathData, load_dataset, load_path, normalized_rms


def _on_control(b: PathData, c: np.ndarray, shift: float = 0.0) -> dict:
    """B's quantities interpolated at the control values c, B's control moved by
    `shift` (B's control sorted)."""
    order = np.argsort(b.control, kind="stable")
    x = b.control[order] + shift
    return {q: np.interp(c, x, getattr(b, q)[order]) for q in ("gamma", "u", "tau", "sigma")}


def on_rows(a: PathData, b: PathData) -> tuple:
    """B's leg read at A's rows from A's start, as a relation's prediction is
    (a leg that starts where an earlier one ended, a CTD after a shear, is
    read on the same control increments).

    Parameters
    ----------
    a, b : PathData
        Legs of one kind.

    Returns
    -------
    tuple
        ({quantity: B's values at A's control values}, boolean mask of A's
        rows inside B's control range).

    Examples
    --------
    >>> vals, inside = on_rows(leg_a, leg_b)      # doctest: +SKIP
    """
    shift = float(a.control[0] - b.control[0])
    inside = (a.control >= float(b.control.min()) + shift) & (a.control <= float(b.control.max()) + shift)
    return _on_control(b, a.control, shift), inside


def _pair(leg: str, pa: PathData, pb: PathData, hi: float | None = None) -> list:
    """Rows {"leg", "kind", "quantity", "nrms", "rows"} of B's leg against A's, on A's
    rows inside B's control range (and below `hi`); [] if fewer than 3 rows."""
    if pa.kind != pb.kind:
        raise ValueError(f"{leg}: a {pa.kind} leg in the first folder but a {pb.kind} leg in the second")
    vals, keep = on_rows(pa, pb)
    if hi is not None:
        keep &= pa.control <= hi
    sub = PathData(pa.name, pa.kind, pa.gamma[keep], pa.u[keep], pa.tau[keep], pa.sigma[keep], pa.stiffness, pa.info)
    if len(sub) < 3:
        return []
    return [{"leg": Path(leg).stem, "kind": pa.kind, "quantity": q, "nrms": v, "rows": len(sub)}
            for q, v in normalized_rms(sub, {k: x[keep] for k, x in vals.items()}).items()
            # tau on a CTD leg is noise around zero: its range is no scale
            if not (pa.kind == "CTD" and q == "tau")]


def leg_differences(a_dir, b_dir) -> list:
    """One row per leg file both folders hold, of the same kind: {"leg", "kind",
    "quantity", "nrms", "rows"}; legs of one folder only are left out."""
    a = {Path(p.name).name: p for p in load_dataset(a_dir)}
    b = {Path(p.name).name: p for p in load_dataset(b_dir)}
    rows = []
    for leg in sorted(a.keys() & b.keys()):
        try:
            rows += _pair(leg, a[leg], b[leg])
        except ValueError as e:
            raise ValueError(f"{e} ({a_dir}, {b_dir})") from None
    return rows


def rate_check_noise(a_dir, b_dir=None) -> dict | None:
    """The run-to-run noise of A's rate check in the same measure: A's half-rate
    CNL leg (ratecheck_cnl_*_halfrate) against A's full-rate leg on the half-rate
    leg's range ("noise"), and, with B, B's full-rate leg against A's on that
    same range ("b"), so that the two are read on one footing. None if A has no
    rate check."""
    halves = sorted(Path(a_dir).glob("ratecheck_cnl_*_halfrate.csv"))  # load_dataset leaves them out
    a = {Path(p.name).stem: p for p in load_dataset(a_dir)}
    full = halves[0].stem[len("ratecheck_"):-len("_halfrate")] if halves else None
    if full not in a:
        return None
    half = load_path(halves[0], "CNL")
    hi = float(half.control.max())
    out = {"leg": full, "gamma_max_mm": hi,
           "noise": {r["quantity"]: r["nrms"] for r in _pair(full, a[full], half)}}
    if b_dir is not None:
        b = {Path(p.name).stem: p for p in load_dataset(b_dir)}
        if full in b:
            out["b"] = {r["quantity"]: r["nrms"] for r in _pair(full, a[full], b[full], hi)}
    return out


def table(rows: list, a_dir, b_dir) -> str:
    """The rows as a text table, the worst value last."""
    if not rows:
        return f"{a_dir} against {b_dir}: no leg in common"
    L = [f"{b_dir} against {a_dir}: RMS of the difference / range of {a_dir}'s quantity",
         f"{'leg':44s} {'kind':4s} {'quantity':8s} {'nrms':>7s} {'rows':>5s}"]
    L += [f"{r['leg']:44s} {r['kind']:4s} {r['quantity']:8s} {r['nrms']:7.4f} {r['rows']:5d}"
          for r in rows]
    worst = max(rows, key=lambda r: r["nrms"])
    L.append(f"worst: {worst['nrms']:.4f} ({worst['leg']}, {worst['quantity']})")
    rc = rate_check_noise(a_dir, b_dir)
    if rc is not None:
        def fmt(d):
            return ", ".join(f"{q} {v:.4f}" for q, v in d.items())
        L.append(f"rate-check noise of {a_dir} ({rc['leg']} at half rate against full rate, "
                 f"gamma <= {rc['gamma_max_mm']:.2f} mm): {fmt(rc['noise'])}")
        if "b" in rc:
            L.append(f"{b_dir}'s {rc['leg']} on the same range: {fmt(rc['b'])}")
    return "\n".join(L)
