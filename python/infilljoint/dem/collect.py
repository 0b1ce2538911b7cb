"""From the raw files LIGGGHTS writes to the contract CSV files: one reader
of a leg (all its parts), used by the run and by re-collection."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..outputs import atomic_output

CSV_HEADER = "gamma_mm,u_mm,tau_MPa,sigma_MPa"


def read_raw(path: Path, block: int = 10):
    """Rows (gamma, u, tau, sigma) in SI and the servo target per row.

    The raw file holds the instantaneous start row (4 columns), samples every
    nout/10 steps (5 columns: ..., sigma_target) and the end row (4 columns).
    Samples are averaged by blocks of ``block`` (one row per nout steps): the
    forces on the plate fluctuate, the block mean is the quasi-static value."""
    start, end, samples = None, None, []
    for line in path.read_text().splitlines():
        a = line.split()
        if not a or a[0].startswith("#"):
            continue
        vals = [float(x) for x in a]
        if len(vals) == 4:
            if start is None:
                start = vals
            else:
                end = vals
        else:
            samples.append(vals[:5])
    rows, extra = [], []
    if start is not None:
        rows.append(start)
        extra.append(math.nan)
    S = np.array(samples) if samples else np.zeros((0, 5))
    for k in range(0, len(S), block):
        blk = S[k:k + block]
        if len(blk) < max(2, block // 2) and k > 0:
            break                      # short tail: the end row follows
        mean = blk.mean(axis=0)
        rows.append(mean[:4].tolist())
        extra.append(float(mean[4]))
    if end is not None:
        rows.append(end)
        extra.append(math.nan)
    return np.array(rows), np.array(extra)


def read_leg(work: Path, legs):
    """Rows (SI) and servo targets of one output file: the raw files of its
    parts in order (a continuation part's start row repeats the previous end
    and is dropped); parts without a raw file are skipped; None if none has."""
    arrs, ext = [], []
    for leg in legs:
        raw = work / f"raw_{leg.name}_{leg.part}.txt"
        if not raw.exists():
            continue
        a, e = read_raw(raw)
        if arrs:
            a, e = a[1:], e[1:]
        arrs.append(a)
        ext.append(e)
    if not arrs:
        return None
    return np.vstack(arrs), np.concatenate(ext)


def collect(branches, work: Path, out: Path, lam: float = 1.0):
    """Assemble legs (all parts of one name) into contract CSV files."""
    files = {}
    for br in branches:
        prev = None
        for leg in br.legs:
            files.setdefault(leg.name, {"legs": [], "branch": br, "prev": prev})
            files[leg.name]["legs"].append(leg)
            if leg.part == 0:
                files[leg.name]["prev"] = prev
            prev = leg.name
    index = []
    series = {}
    for name, info in files.items():
        got = read_leg(work, info["legs"])
        if got is None:
            continue
        A, E = got
        A = A.copy()
        A[:, :2] *= lam                      # DEM metres -> paper-scaled metres
        series[name] = (A, E, info)
        conv = np.column_stack([A[:, 0] * 1e3, A[:, 1] * 1e3, A[:, 2] / 1e6,
                                A[:, 3] / 1e6])
        with atomic_output(out / f"{name}.csv") as tmp, tmp.open("w") as f:
            f.write(CSV_HEADER + "\n")
            for r in conv:
                f.write(",".join(f"{x + 0.0:.6g}" for x in r) + "\n")
        leg0 = info["legs"][0]
        entry = {"file": f"{name}.csv", "kind": leg0.kind,
                 "sigma0_MPa": round(float(conv[0, 3]), 6),
                 "gamma0_mm": round(float(conv[0, 0]), 6),
                 "u0_mm": round(float(conv[0, 1]), 6),
                 "tau0_MPa": round(float(conv[0, 2]), 6),
                 "rows": int(len(conv)),
                 "branch": info["branch"].name}
        if leg0.kind == "CNS":
            entry["K_MPa_per_mm"] = leg0.params["K_MPa_mm"]
        if leg0.kind in ("CNL", "CNS"):
            # the servo holds (CNL) / starts from (CNS) the stress at the start
            entry["sigma_target_MPa"] = round(float(conv[0, 3]), 6)
            entry["sigma_nominal_MPa"] = leg0.params["sig0"] / 1e6
        entry["before"] = _history(info)
        if leg0.kind == "CTD":
            entry["direction"] = "loading" if leg0.params["dir"] > 0 else "unloading"
        index.append(entry)
    return index, series


def _history(info):
    """Human-readable list of the paths that led to this leg's start."""
    br = info["branch"]
    prev = info["prev"]
    chain = []
    if prev:
        chain.append(prev)
    src = br.restart_in
    while src and src != "virgin.restart":
        m = re.match(r"(.*)_g([0-9.]+)\.restart$", src)
        if m:
            chain.append(f"{m.group(1)} up to gamma={m.group(2)} mm")
            src = None
            # the CND/CNL source itself starts from the virgin CTD
            st = re.search(r"sigma(\d+)", m.group(1))
            if st:
                chain.append(f"ctd_virgin_load up to sigma={int(st.group(1))} MPa")
        else:
            m = re.match(r"s_sigma(\d+)\.restart$", src)
            if m:
                chain.append(f"ctd_virgin_load up to sigma={int(m.group(1))} MPa")
            src = None
    chain.append("virgin sample")
    return list(reversed(chain))
