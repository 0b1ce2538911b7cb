"""Figures and tables of docs/block-code.md from the reference host.

    cmake -S . -B build/host && cmake --build build/host -j2
    .venv/bin/python examples/make_plots.py --bin build/host/examples [--out docs/img]

The driver paths come from the Python package (infilljoint.drive, CNL and CNS
legs from (tau, sigma) = (0, 1 MPa)), written as CSV in the contract layout and
read by the host (block_host convergence --reference). Prints the convergence
tables (markdown) on stdout.
"""
from __future__ import annotations

import argparse
import math
import subprocess
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import infilljoint as ij  # noqa: E402

RATES = [0.1, 0.03, 0.01, 0.003, 0.001, 0.0003]


def run(cmd):
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True).stdout


def convergence(bin_dir, mode, ref, tmp, damping):
    extra = ["--K", "5"] if mode == "cns" else []
    out = run([bin_dir / "block_host", "convergence", "--mode", mode, *extra, "--reference", ref,
               "--rates", ",".join(map(str, RATES)), "--damping", damping,
               "--out-prefix", tmp / f"{mode}_{damping}"])
    rows = []
    for line in out.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        v = line.split()
        rows.append(dict(rate=float(v[0]), cycles=int(v[1]), dg=float(v[2]), tau=float(v[3]), u=float(v[4]),
                         seconds=float(v[5])))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", type=Path, required=True, help="folder with block_host")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "img")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    p = ij.Parameters()
    tmp = Path(tempfile.mkdtemp(prefix="ij_host_"))

    refs = {}
    for mode, leg in (("cnl", ij.CNL(gamma=2.0)), ("cns", ij.CNS(gamma=2.0, stiffness=5.0))):
        r = ij.drive(p, [leg], start=ij.Joint(p, sigma=1.0), tol=1e-10, points=2000)
        f = tmp / f"ref_{mode}.csv"
        ij.write_path(f, r.gamma, r.u, r.tau, r.sigma)
        refs[mode] = (f, r)

    # --- convergence with the rate -------------------------------------------------
    tables = {}
    for mode in ("cnl", "cns"):
        for damping in ("drift", "local"):
            tables[mode, damping] = convergence(args.bin, mode, refs[mode][0], tmp, damping)
    _figure_convergence(tables, args.out)
    _figure_direct_shear(refs, tmp, args.out)
    _figure_incline(args.bin, p, tmp, args.out)
    _figure_joint3d(p, args.out)
    _print_tables(tables)


def _figure_convergence(tables, out):
    """host_convergence.png: the host's deviation from the driver against the shear rate."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for k, mode in enumerate(("cnl", "cns")):
        for damping, style in (("drift", "-o"), ("local", "--s")):
            rows = tables[mode, damping]
            ax[k].loglog([r["rate"] for r in rows], [r["tau"] for r in rows], style, label=f"tau, {damping}")
            ax[k].loglog([r["rate"] for r in rows], [r["u"] for r in rows], style, label=f"u, {damping}", alpha=0.6)
        ax[k].set_title(f"direct shear, {mode.upper()}" + (" (K = 5 MPa/mm)" if mode == "cns" else ""))
        ax[k].set_xlabel("shear rate (m/s)")
        ax[k].grid(True, which="both", alpha=0.3)
    ax[0].set_ylabel("max deviation from the driver path (relative)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "host_convergence.png", dpi=110)


def _figure_direct_shear(refs, tmp, out):
    """host_direct_shear.png: the host at three rates against the driver."""
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for k, mode in enumerate(("cnl", "cns")):
        r = refs[mode][1]
        ax[0, k].plot(r.gamma, r.tau, "k-", lw=2.5, label="driver (ij.drive)")
        ax[1, k].plot(r.gamma, r.u, "k-", lw=2.5)
        for rate in (0.1, 0.01, 0.001):
            h = ij.read_path(tmp / f"{mode}_drift_rate{rate:g}.csv")
            ax[0, k].plot(h["gamma"], h["tau"], lw=1, label=f"host, {rate:g} m/s")
            ax[1, k].plot(h["gamma"], h["u"], lw=1)
        ax[0, k].set_title(f"{mode.upper()}, sigma0 = 1 MPa" + (", K = 5 MPa/mm" if mode == "cns" else ""))
        ax[1, k].set_xlabel("gamma (mm)")
    ax[0, 0].set_ylabel("tau (MPa)")
    ax[1, 0].set_ylabel("u (mm, > 0 closure)")
    ax[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "host_direct_shear.png", dpi=110)


def _figure_incline(bin_dir, p, tmp, out):
    """host_incline.png: a block on an inclined joint."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    g, phi = 9.81, math.radians(p.phi_deg)
    for beta, start, style in ((35, "line", "-"), (35, "virgin", "--"), (30, "line", "-"), (25, "virgin", ":")):
        f = tmp / f"incline_{beta}_{start}.csv"
        run([bin_dir / "block_host", "incline", "--beta", beta, "--start", start, "--out", f])
        d = np.loadtxt(f, delimiter=",", skiprows=1, ndmin=2)
        keep = d[:, 0] <= 1.0
        ax[0].plot(d[keep, 0], d[keep, 2], style, label=f"beta {beta}, {start}")
        ax[1].plot(d[keep, 0], d[keep, 4], style, label=f"beta {beta}, {start}")
        b = math.radians(beta)
        acc = g * (math.sin(b) - math.cos(b) * math.tan(phi))
        if acc > 0 and start == "line":
            t = np.linspace(0, 1, 50)
            ax[0].plot(t, acc * t, "k:", lw=0.8)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("down-slope velocity (m/s); dotted: g (sin b - cos b tan phi) t")
    ax[1].axhline(math.tan(phi), color="k", lw=0.8)
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("tau / sigma (line: tan phi)")
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "host_incline.png", dpi=110)


def _figure_joint3d(p, out):
    """joint3d_paths.png: square and circular shear paths at constant normal load."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.5))
    j = ij.Joint3D(p, sigma=1.0)
    pts = [(0.0, 0.0)]
    gs = [(0.0, 0.0)]
    for d in [(1, 0), (0, 1), (-1, 0), (0, -1)] * 2:
        for _ in range(100):
            j.step_cns(d[0] / 100, d[1] / 100)
            pts.append(j.tau)
            gs.append(j.gamma)
    pts, gs = np.array(pts), np.array(gs)
    ax[0].plot(pts[:, 0], pts[:, 1], label="tau (MPa)")
    ax[0].plot(gs[:, 0] * 0.5, gs[:, 1] * 0.5, "k:", lw=0.8, label="gamma x 0.5 (mm)")
    j = ij.Joint3D(p, sigma=1.0)
    pts = [(0.0, 0.0)]
    n = 720
    for k in range(3 * n):
        a0, a1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        j.step_cns(math.cos(a1) - math.cos(a0), math.sin(a1) - math.sin(a0))
        pts.append(j.tau)
    pts = np.array(pts)
    ax[1].plot(pts[:, 0], pts[:, 1], label="tau (MPa)")
    c = np.linspace(0, 2 * math.pi, 200)
    ax[1].plot(0.5 * np.cos(c), 0.5 * np.sin(c), "k:", lw=0.8, label="gamma circle x 0.5 (mm)")
    for a_ in ax:
        t = p.tan_phi
        a_.plot(t * np.cos(c), t * np.sin(c), "r-", lw=0.6, label="|tau| = sigma tan phi")
        a_.set_aspect("equal")
        a_.set_xlabel("tau1")
        a_.set_ylabel("tau2")
        a_.legend(fontsize=7, loc="lower right")
    ax[0].set_title("square shear path, 1 mm sides, CNL 1 MPa")
    ax[1].set_title("circular shear path, R = 1 mm, CNL 1 MPa")
    fig.tight_layout()
    fig.savefig(out / "joint3d_paths.png", dpi=110)


def _print_tables(tables):
    """The convergence tables in Markdown."""
    for (mode, damping), rows in tables.items():
        print(f"\n{mode.upper()}, {damping} damping\n")
        print("| rate (m/s) | cycles | dgamma per cycle (m) | error tau | error u |")
        print("|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['rate']:g} | {r['cycles']} | {r['dg']:.2e} | {r['tau']:.2e} | {r['u']:.2e} |")


if __name__ == "__main__":
    main()
