#!/usr/bin/env python3
"""One command for every benchmark of infilljoint:

    python bench/run.py [--quick] [--no-build] [--out docs]

builds bench/ (CMake, Release, -O3 -march=native), runs the batch-update
throughput benchmark, the NumPy baseline of the same explicit update, the
CNL path timing and the work-precision benchmark; installs the library twice
(the default portable build with run-time CPU dispatch, and the
-DINFILLJOINT_NATIVE=ON build) and times the calls hosts make through the
C ABI against each (bench/hosts.py, bench/host/); prints the figures, and
writes docs/notes/DATE-performance.md (a dated record; docs/performance.md
links the latest) with the tables and docs/img/*.png (log-log
work-precision and tolerance-ratio plots, 2D and 3D), with the machine they
were measured on. Figures are medians over repeated runs; the machine is
shared, so the load average is recorded beside them.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import hosts  # noqa: E402
import numpy_explicit  # noqa: E402

TARGETS = {
    "error_controlled_mups": 50.0,
    "single_eval_mups": 100.0,
    "numpy_ratio": 10.0,
    "cnl_ms": 1.0,
    "tol_ratio": 10.0,
}


def sh(cmd, **kw):
    print("+", " ".join(map(str, cmd)), flush=True)
    return subprocess.run(cmd, check=True, text=True, **kw)


def build(build_dir):
    sh(["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release", "-DINFILLJOINT_BUILD_BENCH=ON",
        "-DINFILLJOINT_BUILD_TESTS=OFF", "-DINFILLJOINT_BUILD_EXAMPLES=OFF"], stdout=subprocess.DEVNULL)
    sh(["cmake", "--build", str(build_dir), "--target", "bench_batch", "bench_paths", "-j2"], stdout=subprocess.DEVNULL)


def run_json(cmd):
    print("+", " ".join(map(str, cmd)), flush=True)
    p = subprocess.run(cmd, check=True, text=True, capture_output=True)
    rows, text = [], []
    for line in p.stdout.splitlines():
        if line.startswith("JSON "):
            rows.append(json.loads(line[5:]))
        else:
            text.append(line)
    print("\n".join(text), flush=True)
    return rows, "\n".join(text)


def machine(build_dir):
    info = {}
    try:
        ls = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in ls.splitlines():
            k, _, v = line.partition(":")
            info[k.strip()] = v.strip()
    except OSError:
        pass
    flags = (build_dir / "bench" / "bench_flags.txt").read_text().splitlines()
    return {
        "cpu": info.get("Model name", platform.processor()),
        "cores": info.get("CPU(s)", str(os.cpu_count())),
        "threads_per_core": info.get("Thread(s) per core", "?"),
        "hypervisor": info.get("Hypervisor vendor", "none"),
        "compiler": flags[0] if flags else "?",
        "flags": flags[1] if len(flags) > 1 else "?",
        "numpy": np.__version__,
        "python": platform.python_version(),
        "os": platform.platform(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }


def numpy_baseline(n, mag, tol, reps):
    """Median seconds per contact of the NumPy explicit update (same state
    and increment distribution as bench_batch)."""
    rng = np.random.default_rng(42)
    c = numpy_explicit.constants()
    s = 0.5 * 40.0 ** rng.uniform(size=n)
    x = 0.95 * c["t"] * rng.uniform(size=n)
    tau0 = np.where(rng.uniform(size=n) < 0.5, -1.0, 1.0) * x * s
    a = 2 * np.pi * rng.uniform(size=n)
    r = mag * 10.0 ** (-rng.uniform(size=n))
    zero = rng.uniform(size=n) < 0.05
    dg = np.where(zero, 0.0, r * np.cos(a))
    du = np.where(zero, 0.0, r * np.sin(a))
    clock = time.thread_time if os.environ.get("IJ_BENCH_CPU_TIME") == "1" else time.perf_counter
    out = {}
    for est in (True, False):
        ts = []
        left = None
        for _ in range(reps):
            tau, sigma, u, gamma = tau0.copy(), s.copy(), np.zeros(n), np.zeros(n)
            t0 = clock()
            left = numpy_explicit.step(c, tau, sigma, u, gamma, dg, du, tol, error_estimate=est)
            ts.append(clock() - t0)
        out[est] = (float(np.median(ts)) / n, float(left.mean()))
    return out


def plot(wp, img_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = list(dict.fromkeys(r["path"] for r in wp))
    schemes = list(dict.fromkeys(r["scheme"] for r in wp))
    markers = dict(zip(schemes, "osD^v<>"))
    fig, axes = plt.subplots(2, 3, figsize=(15, 9))
    for ax, path in zip(axes.flat, paths):
        for sc in schemes:
            rows = [r for r in wp if r["path"] == path and r["scheme"] == sc and r["seconds"] > 0 and r["error"] < 1]
            if not rows:
                continue
            ax.loglog([r["seconds"] for r in rows], [max(r["error"], 1e-16) for r in rows], marker=markers[sc],
                      label=sc, lw=1)
        ax.set_title(path)
        ax.set_xlabel("run time of the path (s)")
        ax.set_ylabel("max error (relative, floors sigma_ref, sigma_ref/N_u0)")
        ax.grid(True, which="both", alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    # tolerance ratio
    ax = axes.flat[len(paths)] if len(paths) < 6 else None
    if ax is not None:
        for path in paths:
            for sc in [s for s in schemes if s.startswith("adaptive")]:
                rows = [r for r in wp if r["path"] == path and r["scheme"] == sc and r["seconds"] > 0]
                ax.loglog([r["value"] for r in rows], [max(r["error"] / r["value"], 1e-8) for r in rows],
                          marker=markers[sc], lw=0.8, label=f"{path}, {sc[9:]}")
        ax.axhline(10.0, color="r", ls="--", lw=1)
        ax.set_xlabel("tolerance asked")
        ax.set_ylabel("achieved error / tolerance")
        ax.set_title("adaptive integrator: error / tol (target <= 10)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=5, ncol=2)
    fig.tight_layout()
    img_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(img_dir / "work_precision.png", dpi=110)
    plt.close(fig)


def _parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--build-dir", default=str(ROOT / "build" / "bench"))
    ap.add_argument("--out", default=str(ROOT / "docs"),
                    help="where notes/DATE-performance.md (the dated record of this run) and img/ go")
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--increment", type=float, default=1e-5, help="largest increment (mm); sizes span a decade below")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--rounds", type=int, default=0, help="rounds of the batch benchmark (default 15, quick 5)")
    ap.add_argument("--clock", choices=("auto", "wall", "cpu"), default="auto",
                    help="wall clock, or each thread's CPU time (bench/bench_clock.hpp); auto: CPU time when the "
                         "1-min load average exceeds the number of CPUs less one half")
    return ap


def main():
    args = _parser().parse_args()
    build_dir = Path(args.build_dir)
    out = Path(args.out)
    if not args.no_build:
        build(build_dir)
        hosts.build(build_dir)
    load0 = os.getloadavg()
    cpu_clock = args.clock == "cpu" or (args.clock == "auto" and load0[0] > (os.cpu_count() or 1) - 0.5)
    os.environ["IJ_BENCH_CPU_TIME"] = "1" if cpu_clock else "0"
    rounds = args.rounds or (5 if args.quick else 15)
    host = hosts.measure(build_dir, args.n if not args.quick else args.n // 4, max(3, rounds * 3 // 5),
                         args.increment, args.tol, args.quick, HOST_L2_CONTACTS)
    host_paths, host_targets = hosts.figures(host)
    bexe = str(build_dir / "bench" / "bench_batch")
    batch, _ = run_json([bexe, str(args.n), str(rounds), str(args.increment), str(args.tol)])
    batch_l2, _ = run_json([bexe, str(L2_CONTACTS), str(rounds), str(args.increment), str(args.tol), "0"])
    # sweep of the increment size: fallback fraction and time of the default kernel
    sweep = []
    for mag in hosts.SWEEP:
        rows, _ = run_json([bexe, str(args.n // 4), "3", str(mag), str(args.tol), "0"])
        sweep += rows
    npb = numpy_baseline(args.n, args.increment, args.tol, 3 if args.quick else 5)
    paths, _ = run_json([str(build_dir / "bench" / "bench_paths")] + (["quick"] if args.quick else []))
    load1 = os.getloadavg()
    mach = machine(build_dir)
    mach["load"] = f"{load0[0]:.2f} at start, {load1[0]:.2f} at end (1-min load average, {mach['cores']} CPUs)"
    mach["isa"] = isa_line(host)
    mach["clock"] = ("each thread's CPU time (IJ_BENCH_CPU_TIME=1: time descheduled not counted; the 2-thread "
                     "figures count one thread)" if cpu_clock else "wall clock")

    by = {r["name"]: r for r in batch}
    cnl = {r["points"]: r for r in paths if r["bench"] == "cnl_path"}
    wp = [r for r in paths if r["bench"] == "wp"]
    refs = {r["path"]: r["uncertainty"] for r in paths if r["bench"] == "wp_ref"}
    summary = _summary(by, npb, cnl, wp)
    host_targets += hosts.header_targets(by)
    why_missed = bounds({"batch": by, "batch_l2": {r["name"]: r for r in batch_l2},
                         "host": hosts.table(host["portable"]), "host_l2": hosts.table(host["l2"])})
    print("\n== figures ==")
    for name, target, value in summary:
        print(f"{name:55s} target {target:>8s}  measured {value}")
    print("\n== issue 12 targets (through the installed C ABI) ==")
    for t in host_targets:
        print(f"{t['target']:80s} <= {t['limit']:<6g} {t['value']:10.3g}  {t['met']:9s} {t['detail']}")

    plot(wp, out / "img")
    plot_wp3d(host["wp3d"], out / "img")
    # a dated record beside the others (docs/notes); docs/performance.md is the user page that explains them
    record = out / "notes" / f"{time.strftime('%Y-%m-%d')}-performance.md"
    write_md(record, mach, summary, batch, sweep, npb, cnl, wp, refs, args, host, host_paths, host_targets,
             why_missed)
    print(f"\nwrote {record} and {out / 'img'}/work_precision*.png")


def _summary(by, npb, cnl, wp):
    """The figures table: (name, target, measured) of the batch rows `by`
    (by name), the NumPy baseline npb, the CNL path rows cnl (by points) and
    the work-precision rows wp."""
    ec = by["explicit, error-controlled (default options)"]
    se = by["single evaluation (default options)"]
    floor = by["floor: copy-and-add over the same arrays"]
    coul = by["Coulomb-slip joint, same arrays"]
    np_ec, np_se = npb[True][0] * 1e9, npb[False][0] * 1e9
    adaptive = [r for r in wp if r["scheme"].startswith("adaptive") and 1e-10 <= r["value"] <= 1e-3]
    worst = max(adaptive, key=lambda r: r["error"] / r["value"])

    def mups(ns):
        return 1e3 / ns

    summary = [
        ("error-controlled explicit batch update (M updates/s)", f">= {TARGETS['error_controlled_mups']:.0f}",
         f"{mups(ec['median_ns']):.1f} (median of all rounds, {ec['median_ns']:.2f} ns); "
         f"{mups(ec['quiet_ns']):.1f} (median of the {ec['quiet_rounds']} quiet rounds, {ec['quiet_ns']:.2f} ns); "
         f"best round {mups(ec['min_ns']):.1f}; {ec['floor_ratio']:.2f}x the floor of the same round; "
         f"fallback {100 * ec['fallback']:.4f} %"),
        ("single-evaluation mode (M updates/s)", f">= {TARGETS['single_eval_mups']:.0f}",
         f"{mups(se['median_ns']):.1f} (median of all rounds, {se['median_ns']:.2f} ns); "
         f"{mups(se['quiet_ns']):.1f} (median of the quiet rounds, {se['quiet_ns']:.2f} ns); "
         f"best round {mups(se['min_ns']):.1f}; {se['floor_ratio']:.2f}x the floor of the same round"),
        ("memory-bandwidth floor, same arrays (M updates/s)", "limit",
         f"{mups(floor['median_ns']):.1f} (median of all rounds, {floor['median_ns']:.2f} ns); "
         f"{mups(floor['quiet_ns']):.1f} (quiet rounds); best {mups(floor['min_ns']):.1f}"),
        ("ratio to plain vectorized NumPy, error-controlled", f">= {TARGETS['numpy_ratio']:.0f}x",
         f"{np_ec / ec['median_ns']:.1f}x (NumPy {np_ec:.1f} ns/update)"),
        ("ratio to plain vectorized NumPy, single evaluation", f">= {TARGETS['numpy_ratio']:.0f}x",
         f"{np_se / se['median_ns']:.1f}x (NumPy {np_se:.1f} ns/update)"),
        ("cost relative to a Coulomb-slip joint (same arrays)", "reported",
         f"error-controlled {ec['median_ns'] / coul['median_ns']:.1f}x, single evaluation "
         f"{se['median_ns'] / coul['median_ns']:.1f}x (Coulomb {coul['median_ns']:.2f} ns)"),
        ("full CNL path to 5 mm, tol 1e-6, C++ drive (ms)", "< 1",
         ", ".join(f"{cnl[k]['seconds'] * 1e3:.3f} ({k} points)" for k in sorted(cnl))),
        ("adaptive error / tol, tol 1e-3 .. 1e-10 (worst)", "<= 10",
         f"{worst['error'] / worst['value']:.1f} ({worst['path']}, {worst['scheme']}, tol {worst['value']:g})"),
    ]
    for sc in sorted({r["scheme"] for r in adaptive}):
        w = max((r for r in adaptive if r["scheme"] == sc), key=lambda r: r["error"] / r["value"])
        summary.append((f"  error / tol, worst of {sc}", "<= 10",
                        f"{w['error'] / w['value']:.2f} ({w['path']}, tol {w['value']:g})"))
    return summary


def isa_line(host):
    """The CPU's vector extensions and the kernel build the dispatch chose."""
    flags = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    has = [f for f in ("sse2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl", "avx512bw") if f in flags]
    return (f"CPU flags {' '.join(has) or '?'}; the portable build's dispatch chose "
            f"{host['portable'][0]['isa']}")


def plot_wp3d(rows, img_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    wp = [r for r in rows if r["bench"] == "wp3d" and r["status"] == 0]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, path in zip(axes, ("circle", "square")):
        tsweep = [r for r in wp if r["path"] == path and r["increments"] == 400]
        nsweep = [r for r in wp if r["path"] == path and r["tol"] == 1e-6]
        ax.loglog([r["seconds"] for r in tsweep], [max(r["error"], 1e-16) for r in tsweep], "o-",
                  label="400 increments, tol 1e-2 .. 1e-10")
        ax.loglog([r["seconds"] for r in nsweep], [max(r["error"], 1e-16) for r in nsweep], "s--",
                  label="tol 1e-6, 40 .. 4000 increments")
        for r in tsweep:
            ax.annotate(f"{r['tol']:g}", (r["seconds"], max(r["error"], 1e-16)), fontsize=6)
        for r in nsweep:
            ax.annotate(str(r["increments"]), (r["seconds"], max(r["error"], 1e-16)), fontsize=6)
        ax.set_title(f"3D, {path} shear path at constant u (ij_step3d)")
        ax.set_xlabel("run time of the path (s)")
        ax.set_ylabel("max error vs the same increments at tol 1e-12")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    img_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(img_dir / "work_precision_3d.png", dpi=110)
    plt.close(fig)


# What bounds an issue-12 target where this run does not meet it (by the
# target's name). Every figure in these texts is measured in this run: f has
# the tables of bench_batch (out of cache: "batch"; every array in L2:
# "batch_l2") and of bench_host's portable build (out of L2: "host"; the
# sub-contacts in L2: "host_l2").
L2_CONTACTS = 10_000  # bench_batch with every array in L2
HOST_L2_CONTACTS = 20_000  # bench_host main: the single calls on a tenth of them


def bounds(f):
    b, bl2, H, Hl2 = f["batch"], f["batch_l2"], f["host"], f["host_l2"]
    soa_l2 = bl2["explicit, error-controlled (default options)"]
    floor = b["floor: copy-and-add over the same arrays"]
    aos_name = next(k for k in ("portable dispatch: AoS step_batch", "AoS step_batch (ij_step_batch path)") if k in bl2)
    aos_l2 = bl2[aos_name]
    aos_floor = hosts.med(H[hosts.FLOOR["aos"]]["ns"])
    jm, s3 = "jmodel run(), one sub-contact per call", "ij_step3d, one contact per call"
    return {
        "ij_step /": "one contact per call: one Heun step with no other contact beside it (the batch takes 8 "
                     "contacts per vector iteration with AVX2, 64 with AVX-512: explicit.hpp, ChunkCode, whose "
                     "choice for AVX2 halved the batch's time and so raised this ratio); it is the batch's arithmetic one "
                     "contact at a time (about 790 instructions in 2D, 1000 in 3D, at about 2.7 per cycle: "
                     "callgrind and perf), which the AVX2 batch does for 4 contacts per instruction: the ratio is "
                     "about the vector width (against the SSE2 batch, INFILLJOINT_ISA=sse2, 1.8). A -march=native "
                     "single call gains nothing, and taking the log -> exp chain of sigma^n out entirely saved "
                     "only 6-8 % in an A/B test. Zero increments (5 % of the contacts here) are short-cut "
                     "(detail::zero_increment).",
        "ij_step3d /": "as ij_step; the 3D step's end point adds a frame (two square roots and a division).",
        "jmodel run()": "the shim's own work and memory: beside ij_step3d run() builds the frame of tau and ds "
                        "(norms and divisions), the forces and the flags (ij_state3d_project only for a host "
                        "state not certainly inside), and out of L2 each call misses on the host's State (in the "
                        "bench host one deque node of 512 bytes per sub-contact) and on the clone's object, where "
                        "ij_step3d reads a 72-byte ij_state3d from a contiguous array. With the sub-contacts in L2 "
                        f"(bench_host main {HOST_L2_CONTACTS}, this run) run() costs "
                        f"{hosts.ratio(Hl2[jm], Hl2[s3]):.2f}x ij_step3d, out of L2 (the table) "
                        f"{hosts.ratio(H[jm], H[s3]):.2f}x.",
        "ij_step_batch /": "the kernel's arithmetic: with the states in L2 (bench_batch, "
                           f"{L2_CONTACTS} contacts, {aos_name}) it takes {aos_l2['median_ns']:.1f} ns/contact, "
                           f"{aos_l2['median_ns'] / aos_floor:.1f}x this floor with no memory wait at all.",
        "ij_step_batch at increments 0.001": "about half the contacts need 2 to 16 explicit substeps at 1e-3 mm "
                                             "(their Euler estimate grows like the square of the increment), and "
                                             "each substep costs a full explicit step.",
        "ij_step3d_batch at increments 0.001": "as in 2D; the 3D substeps also keep the turn of tau per substep "
                                               "within a quarter radian, and the contacts that still fall back "
                                               "(crossings inside the increment) take the scalar step3d.",
        "structure of arrays": "the kernel's arithmetic: with every array in L2 (bench_batch, "
                               f"{L2_CONTACTS} contacts) it takes {soa_l2['median_ns']:.1f} ns/contact, "
                               f"{soa_l2['median_ns'] / floor['median_ns']:.1f}x the out-of-cache floor "
                               f"({floor['median_ns']:.2f} ns) with no memory wait at all.",
        "arrays of ij_state": "memory: with the states in L2 (bench_batch, "
                              f"{L2_CONTACTS} contacts) the ratio is "
                              f"{bl2['AoS step_batch (ij_step_batch path)']['median_ns'] / soa_l2['median_ns']:.2f}; "
                              "out of cache the gather of each chunk waits for the states' lines (the ij_state "
                              f"floor, {b['floor: copy-and-add over ij_state arrays']['median_ns']:.2f} ns/contact), "
                              "which the structure-of-arrays kernel overlaps with its arithmetic.",
    }


def host_md(host, paths, targets, why_missed):
    """The sections of performance.md measured through the installed C ABI."""
    L = []
    P = hosts.table(host["portable"])
    L.append("## Issue 12 targets, through the installed C ABI\n")
    L.append("`bench/host/bench_host.cpp` is built against the installed library (`find_package(infilljoint)`), "
             "twice: against the default portable build (batch kernels for SSE2, AVX2 and AVX-512, one chosen at "
             "run time) and against a `-DINFILLJOINT_NATIVE=ON` build. Ratios are medians over rounds of the "
             "per-round ratio (kernels timed round-robin in one process); ratios between the two builds (separate "
             "processes) compare their floor-normalized times.\n")
    L.append("| target | limit | measured | | detail |\n|---|---|---|---|---|")
    for t in targets:
        L.append(f"| {t['target']} | <= {t['limit']:g} | {t['value']:.3g} | {t['met']} | {t['detail']} |")
    missed = [(t["target"], why) for t in targets if t["met"] == "not met"
              for key, why in why_missed.items() if t["target"].startswith(key)]
    if missed:
        L.append("\nWhat bounds the targets not met:\n")
        L += [f"- {what}: {why}" for what, why in missed]
    n = host["portable"][0]["n"]
    L.append("\n## The calls hosts make (C ABI), portable build against native\n")
    L.append(f"{n} contacts (one contact per call: the first {P['ij_step, one contact per call']['n']}), the "
             "states and increments of the batch figures below; 3D: tau and the shear increment turned to "
             "independent random directions in the plane. Rounds: "
             f"{len(P['ij_step_batch']['ns'])}. 'x floor': the copy-and-add over the same arrays "
             "(ij_state, ij_state3d or structure of arrays) timed in the same round.\n")
    L.append("| path | portable ns/update | x floor | native ns/update | x floor | portable / native |\n"
             "|---|---|---|---|---|---|")
    for p in paths:
        L.append(f"| {p['name']} | {p['ns']:.2f} | {p['x_floor']:.2f} | {p['native_ns']:.2f} | "
                 f"{p['native_x_floor']:.2f} | {p['x_floor'] / p['native_x_floor']:.2f} |")
    if host["isa"]:
        L.append("\nThe portable build with a lower instruction set forced (`INFILLJOINT_ISA`), what a host on an "
                 "older CPU gets:\n")
        L.append("| instruction set | path | ns/update | x floor | vs the chosen one |\n|---|---|---|---|---|")
        for rows in host["isa"].values():
            T = hosts.table(rows)
            for name in ("ij_step_batch", "ij_step3d_batch"):
                g = hosts.FLOOR[T[name]["group"]]
                x = hosts.ratio(T[name], T[g])
                x0 = hosts.ratio(P[name], P[g])
                L.append(f"| {T[name]['isa']} | {name} | {hosts.med(T[name]['ns']):.2f} | {x:.2f} | {x / x0:.2f}x |")
    L.append("\n## Increment size (C ABI, portable build)\n")
    L.append("ij_step_batch and ij_step3d_batch on n/4 contacts, increments log-uniform in [size/10, size], 3 rounds; "
             "substepped = contacts taken in 2 to 64 explicit substeps, fallback = contacts handed to the scalar "
             "step.\n")
    L.append("| largest increment (mm) | ij_step_batch ns/update | x floor | vs 1e-6 mm | substepped | fallback | "
             "ij_step3d_batch ns/update | x floor | vs 1e-6 mm | substepped | fallback |\n"
             "|---|---|---|---|---|---|---|---|---|---|---|")
    base = None
    for mag, rows in host["sweep"].items():
        T = hosts.table(rows)
        x2 = hosts.ratio(T["ij_step_batch"], T[hosts.FLOOR["aos"]])
        x3 = hosts.ratio(T["ij_step3d_batch"], T[hosts.FLOOR["aos3"]])
        base = base or (x2, x3)
        r = T["ij_step_batch"]
        L.append(f"| {mag:g} | {hosts.med(r['ns']):.2f} | {x2:.2f} | {x2 / base[0]:.2f} | "
                 f"{100 * r['substepped']:.3f} % | {100 * r['fallback']:.3f} % | "
                 f"{hosts.med(T['ij_step3d_batch']['ns']):.2f} | {x3:.2f} | {x3 / base[1]:.2f} | "
                 f"{100 * r['substepped3d']:.3f} % | {100 * r['fallback3d']:.3f} % |")
    wp = [r for r in host["wp3d"] if r["bench"] == "wp3d"]
    L.append("\n## 3D work-precision (C ABI)\n")
    L.append("![3D work-precision](img/work_precision_3d.png)\n")
    L.append("`ij_step3d` at constant normal displacement (du = 0, as a displacement-controlled host applies it) "
             "from sigma = 5 MPa, tau = 0, along a circle (radius 0.5 mm, one turn from the origin) and a square "
             "(side 1 mm), in N straight increments (chords) per path. Error: the maximum over the increments of "
             "|d tau|/(sigma_ref + |tau|), |d sigma|/(sigma_ref + |sigma|) against the same increments at tol "
             "1e-12 (so the chords' departure from the circle is not counted); uncertainty: that reference "
             "against tol 1e-13. Time: median of repeated runs of the whole path.\n")
    L.append("| path | increments | tol | error | error / tol | run time (ms) | reference uncertainty |\n"
             "|---|---|---|---|---|---|---|")
    for r in wp:
        L.append(f"| {r['path']} | {r['increments']} | {r['tol']:g} | {r['error']:.2e} | "
                 f"{r['error'] / r['tol']:.3f} | {r['seconds'] * 1e3:.3f} | {r['uncertainty']:.1e} |")
    L.append(f"\nLoad during the host benchmarks: {host['load'][0]:.2f} at start, {host['load'][1]:.2f} at end.\n")
    return L


def write_md(path, mach, summary, batch, sweep, npb, cnl, wp, refs, args, host, host_paths,  # noqa: PLR0913, PLR0917
             host_targets, why_missed):  # (the record's sections, one argument each: it only formats them)
    L = []
    L.append("# Performance\n")
    L.append("Generated by `python bench/run.py` (the one command: builds `bench/`, runs everything, "
             "writes this dated record, `docs/img/work_precision.png` and `docs/img/work_precision_3d.png`; "
             "point docs/performance.md's link at it). "
             "Do not edit the tables by hand.\n")
    L.append("## Machine\n")
    for k in ("cpu", "cores", "threads_per_core", "hypervisor", "isa", "compiler", "flags", "numpy", "python", "os",
              "date", "load", "clock"):
        L.append(f"- {k}: {mach[k]}")
    L.append("\nThe machine is shared (other builds, a DEM run): all figures are medians over repeated runs, "
             "timed round-robin so the load falls on every kernel alike; compare ratios rather than absolute "
             "times.\n")
    L += host_md(host, host_paths, host_targets, why_missed)
    L.append("## Targets of the header kernels (bench_batch, -march=native)\n")
    L.append("| figure | target | measured |\n|---|---|---|")
    for name, target, value in summary:
        L.append(f"| {name} | {target} | {value} |")
    L.append(f"\nBatch figures: one core, {batch[0]['n']} contacts, structure of arrays, states inside the "
             "domain (sigma log-uniform in 0.5-20 MPa, |tau|/sigma uniform in [0, 0.95 tan phi], both signs), "
             f"increments in random directions with sizes log-uniform in [{args.increment / 10:g}, "
             f"{args.increment:g}] mm (explicit-size: one Heun-Euler step meets tol = {args.tol:g}), 5 % zero "
             "increments (skipped).\n")
    L.append("## Batch kernels and the cost of each compile-time option\n")
    L.append("`explicit_batch<BatchOptions<ErrorEstimate, Substepping, Tangent, Opening>>` "
             "(cpp/include/infilljoint/explicit.hpp); `step_batch` and `ij_step_batch` use the default "
             "options. Fallback = contacts handed to the scalar `step` (or refused without substepping).\n")
    L.append("| kernel | median ns/update | quiet-round median ns | best round ns | M updates/s (median, quiet) "
             "| x floor (same round) | fallback |\n|---|---|---|---|---|---|---|")
    for r in batch:
        L.append(f"| {r['name']} | {r['median_ns']:.2f} | {r['quiet_ns']:.2f} | {r['min_ns']:.2f} | "
                 f"{1e3 / r['median_ns']:.1f}, {1e3 / r['quiet_ns']:.1f} | {r['floor_ratio']:.2f} | "
                 + (f"{100 * r['fallback']:.4f} % |" if r["fallback"] >= 0 else "not counted |"))
    L.append(f"| NumPy, same explicit update, error-controlled | {npb[True][0] * 1e9:.1f} | | | "
             f"{1e-6 / npb[True][0]:.1f} | | {100 * npb[True][1]:.4f} % (flagged) |")
    L.append(f"| NumPy, same explicit update, single evaluation | {npb[False][0] * 1e9:.1f} | | | "
             f"{1e-6 / npb[False][0]:.1f} | | {100 * npb[False][1]:.4f} % (flagged) |")
    L.append(f"\nRounds: {batch[0]['quiet_rounds']} of the rounds were quiet (the bandwidth floor of that round "
             "within 25 % of its best, i.e. the core was not shared at that moment); 'quiet-round median' is the "
             "median over those. 'x floor' is the median over all rounds of the kernel's time divided by the "
             "copy-and-add floor timed in the same round: it does not depend on the load. 'best round' is the "
             "fastest round.\n")
    L.append("\nIncrement size against the fallback fraction (default kernel, n/4 contacts, 3 rounds):\n")
    L.append("| largest increment (mm) | kernel | median ns/update | fallback |\n|---|---|---|---|")
    for r in sweep:
        if r["name"] in ("explicit, error-controlled (default options)", "single evaluation (default options)"):
            L.append(f"| {r['increment']:g} | {r['name']} | {r['median_ns']:.2f} | {100 * r['fallback']:.4f} % |")
    L.append("\n## Full CNL path\n")
    L.append("`drive` (Dormand-Prince 5(4)) from sigma = 5 MPa, tau = 0, CNL to gamma = 5 mm, tol = 1e-6; "
             "median run time by number of output rows (each row is one increment of the driver):\n")
    L.append("| points | ms | substeps |\n|---|---|---|")
    for k in sorted(cnl):
        L.append(f"| {k} | {cnl[k]['seconds'] * 1e3:.3f} | {cnl[k]['substeps']} |")
    L.append("\nThe mixed-control condition (dsigma + K du = 0) is solved for du at every rate evaluation. "
             "It was a bracket expansion from 2^-30 |dgamma| plus Illinois (~80 evaluations of eq. 13 per "
             "rate; 1.7 ms for 200 points); a warm-started secant from the segment's previous root now "
             "converges in 3-4 (bracketing kept as the fallback): 0.53 ms for 200 points.\n")
    L.append("## Work-precision\n")
    L.append("![work-precision](img/work_precision.png)\n")
    L.append("Paths (Table 2 parameters): CTD virgin -> u = 0.58 mm -> 0.30 mm; CND, CNL from sigma0 = 5 MPa "
             "to gamma = 5 mm; CNS with K = 10 MPa/mm to 5 mm; cyclic CNL at 5 MPa, gamma 0 -> 1 -> -1 -> 1 -> "
             "-1 -> 0 mm. Reference: adaptive Dormand-Prince at tol 1e-12 with 100 rows per leg (its difference "
             "to tol 1e-13 is given). Error: the maximum over the rows of |d tau|/(sigma_ref + |tau|), "
             "|d sigma|/(sigma_ref + |sigma|), |d u|/(sigma_ref/N_u0 + |u|). Schemes: single evaluation of "
             "eq. 13 per host step (moduli frozen at the step start, mixed control solved with them, state "
             "clamped into the domain), 100-10^5 host steps per leg; fixed Heun substeps (1-256) inside the "
             "100 host steps; the adaptive integrator at tol 1e-2..1e-11 with each tableau.\n")
    L.append("| path | reference uncertainty |\n|---|---|")
    for p, u in refs.items():
        L.append(f"| {p} | {u:.1e} |")
    L.append("\n| path | scheme | parameter | error | run time (ms) | error / tol |\n|---|---|---|---|---|---|")
    for r in wp:
        ratio = f"{r['error'] / r['value']:.2f}" if r["param"] == "tol" else ""
        L.append(f"| {r['path']} | {r['scheme']} | {r['param']} = {r['value']:g} | {r['error']:.2e} | "
                 f"{r['seconds'] * 1e3:.3f} | {ratio} |")
    L.append(NOTES)
    path.write_text("\n".join(L) + "\n")


NOTES = """
## Reading the results

- **Explicit fast path.** One Heun-Euler step per contact: eq. 13 at the
  start, the Euler end point, eq. 13 there; the difference is the error
  estimate of the Euler solution, tested against the integrator's own norm
  (relative tol with the floor sigma_ref, shrinking like (sigma/sigma_ref)^n
  below it) - the estimate decides. The propagated Heun solution is
  second order, so the accepted result is well inside tol. Contacts that
  fail the estimate, are open, at sigma = 0, on the Mohr-Coulomb line, or
  whose Euler or Heun end point crosses x = tan(phi_c), the line or tau = 0,
  take the full scalar `step` (Dormand-Prince, events located). The end-point
  evaluation reuses the start's exponentials (exp(-x/t), 20^(x/t),
  (sigma/sigma_ref)^n) through short series in the change of x and sigma,
  so it costs a third of the first. The kernel vectorizes (own polynomial
  exp/log; no -ffast-math: every NaN fails a comparison and goes to the
  scalar path, which returns its documented code). Vectorization needs an
  OpenMP simd loop (`-fopenmp`, or `-fopenmp-simd -DINFILLJOINT_OPENMP_SIMD`),
  `-fno-math-errno`, and AVX-512 or AVX2 with `-fno-trapping-math` (neither
  flag changes NaN/inf semantics). With the x86-64 baseline (SSE2) it does
  not vectorize (GCC 12 keeps control flow in the loop; AVX without AVX2
  would vectorize it with 16-byte vectors): see the instruction-set table.
- **Portable builds.** The C ABI library and the Python module are built
  portable by default: `cpp/src/batch_kernels.cpp` (the header kernels
  behind `ij_step_batch`, `ij_step3d_batch` and `step_batch`) is compiled
  three times, for SSE2, AVX2 + FMA and AVX-512 (F/DQ/VL/BW), and
  `cpp/src/dispatch.cpp` picks the best the CPU and OS support at the first
  batch call (`__builtin_cpu_supports`); `ij_batch_isa()` /
  `infilljoint.batch_isa()` name it, `INFILLJOINT_ISA=sse2|avx2|avx512`
  forces a lower one. Each build includes the core inside a namespace of its
  own and applies the instruction set by a target pragma to that namespace
  only, so no inline function of the core, the standard library or Eigen is
  shared between builds (the linker would keep one copy of each, possibly
  the AVX-512 one for every caller). FMA contraction is off everywhere, so
  every build gives the same bits (`tests/cpp/test_dispatch.cpp` and
  `tests/python/test_dispatch.py` compare them). `-DINFILLJOINT_NATIVE=ON`
  builds one `-march=native` kernel instead; other compilers and CPUs get
  one build at the default flags. The single-contact calls (`ij_step`,
  `ij_step3d`) are scalar and are not dispatched.
- **Single evaluation** (`BatchOptions<false>`): the Euler step with the same
  domain and switch checks, no estimate (hosts that choose it own the error:
  see the work-precision plot - first order, and stuck at the virgin state
  on CTD, where N_u vanishes like sigma^(1/3): the scalar path, which uses the
  closed form there, is taken instead).
- **Memory floor.** The update streams 6 doubles in and 4 doubles plus a
  status int out per contact; the copy-and-add over the same arrays is the
  bandwidth limit of this machine, and a Coulomb joint written the same way
  sits on it. The joint relation costs a small multiple of it.
- **Adaptive integrator, error / tol.** The tolerance is a local (per
  substep) tolerance. Heun-Euler and Dormand-Prince stay below ~1.3x on every
  path; Bogacki-Shampine exceeds 10x on the cyclic path at tol <= 1e-7
  because its global error is the sum of ~1300 local errors (their number
  grows as tol^(-1/3)): the error grows with the number of substeps, not of
  host increments (same error with 1 or 100 rows per leg). Error-per-unit-
  step control would bound it, at a cost; use Dormand-Prince (the default)
  when the path is long.
- **Fixed substeps** converge slowly and not monotonically: the right-hand
  side switches at x = tan(phi_c), on the line and at every reversal, which
  caps a fixed-step scheme at first order; the event-located adaptive
  integrator is the cheapest way to a given accuracy below ~1e-4.
"""


if __name__ == "__main__":
    main()
