"""Two DEM data folders leg by leg (`infilljoint dem check A --against B`).

The measure is the validation measure (RMS of the difference over the leg /
range of A's quantity, `data.normalized_rms`) with B's leg in place of a
relation's prediction, on the rows of A inside B's range of the control
variable. Between two samples of the same deck (another seed) it is the
DEM's own scatter: a relation calibrated on one sample cannot be expected to
predict the other one closer than that. No compiled core."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..data import PathData, load_dataset, normalized_rms


def _on_control(b: PathData, c: np.ndarray) -> dict:
    """B's quantities interpolated at the control values c (B's control sorted)."""
    order = np.argsort(b.control, kind="stable")
    x = b.control[order]
    return {q: np.interp(c, x, getattr(b, q)[order]) for q in ("gamma", "u", "tau", "sigma")}


def _within(a: PathData, lo: float, hi: float) -> PathData:
    keep = (a.control >= lo) & (a.control <= hi)
    return PathData(a.name, a.kind, a.gamma[keep], a.u[keep], a.tau[keep], a.sigma[keep],
                    a.stiffness, a.info)


def leg_differences(a_dir, b_dir) -> list:
    """One row per leg file both folders hold, of the same kind: {"leg", "kind",
    "quantity", "nrms", "rows"}; legs of one folder only are left out."""
    a = {Path(p.name).name: p for p in load_dataset(a_dir)}
    b = {Path(p.name).name: p for p in load_dataset(b_dir)}
    rows = []
    for leg in sorted(a.keys() & b.keys()):
        pa, pb = a[leg], b[leg]
        if pa.kind != pb.kind:
            raise ValueError(f"{leg}: a {pa.kind} leg in {a_dir} but a {pb.kind} leg in {b_dir}")
        sub = _within(pa, float(pb.control.min()), float(pb.control.max()))
        if len(sub) < 3:
            continue
        for q, v in normalized_rms(sub, _on_control(pb, sub.control)).items():
            if pa.kind == "CTD" and q == "tau":
                continue    # tau on a CTD leg is noise around zero: its range is no scale
            rows.append({"leg": Path(leg).stem, "kind": pa.kind,
                         "quantity": q, "nrms": v, "rows": len(sub)})
    return rows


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
    return "\n".join(L)
