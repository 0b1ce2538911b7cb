"""The host-side benchmarks of bench/run.py: the library installed twice
(the default portable build with run-time CPU dispatch, and the
-DINFILLJOINT_NATIVE=ON build), bench/host/bench_host built against each as
a host links it (with the 3DEC plugin of the same build, against the
stand-in SDK), and the figures of issue 12 computed from its per-round
times (medians of per-round ratios, so that the load of a shared machine
cancels)."""
import json
import os
import statistics
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = {"portable": "OFF", "native": "ON"}
ISAS = ("sse2", "avx2", "avx512")
SWEEP = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2)

FLOOR = {"aos": "floor: copy-and-add over ij_state arrays", "aos3": "floor: copy-and-add over ij_state3d arrays",
         "soa": "floor: copy-and-add over structure of arrays"}


def sh(cmd, **kw):
    print("+", " ".join(map(str, cmd)), flush=True)
    return subprocess.run(cmd, check=True, text=True, **kw)


def build(build_dir):
    """Installs both library builds under build_dir and builds the host bench against each."""
    for v, native in VARIANTS.items():
        lib, prefix, host = build_dir / f"lib-{v}", build_dir / f"prefix-{v}", build_dir / f"host-{v}"
        sh(["cmake", "-S", str(ROOT), "-B", str(lib), "-DCMAKE_BUILD_TYPE=Release", f"-DINFILLJOINT_NATIVE={native}",
            "-DINFILLJOINT_BUILD_TESTS=ON", "-DINFILLJOINT_BUILD_EXAMPLES=OFF", f"-DCMAKE_INSTALL_PREFIX={prefix}"],
           stdout=subprocess.DEVNULL)  # tests on: the 3DEC plugin against the stand-in SDK is a test target
        sh(["cmake", "--build", str(lib), "--target", "infilljoint_c", "jmodelinfilljoint_standin", "-j2"],
           stdout=subprocess.DEVNULL)
        sh(["cmake", "--install", str(lib)], stdout=subprocess.DEVNULL)
        cfg = next(prefix.glob("lib*/cmake/infilljoint"))
        sh(["cmake", "-S", str(ROOT / "bench" / "host"), "-B", str(host), "-DCMAKE_BUILD_TYPE=Release",
            f"-Dinfilljoint_DIR={cfg}", f"-DIJ_JMODEL_BUILD={lib / 'plugins' / 'itasca'}"], stdout=subprocess.DEVNULL)
        sh(["cmake", "--build", str(host), "-j2"], stdout=subprocess.DEVNULL)


def run(build_dir, variant, args, isa=None):
    env = dict(os.environ)
    env.pop("INFILLJOINT_ISA", None)
    if isa:
        env["INFILLJOINT_ISA"] = isa
    cmd = [str(build_dir / f"host-{variant}" / "bench_host")] + [str(a) for a in args]
    print("+", ("INFILLJOINT_ISA=" + isa + " ") if isa else "", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, check=True, text=True, capture_output=True, env=env)
    rows = [json.loads(line[5:]) for line in p.stdout.splitlines() if line.startswith("JSON ")]
    load = os.getloadavg()[0]
    for r in rows:
        r["variant"], r["load"] = variant, load
    return rows


def pool(a, b):
    """Rows of two runs of one benchmark, their per-round times joined (the
    untimed checks kept from the later run)."""
    if not a:
        return b
    times = {r["name"]: r["ns"] for r in a if "ns" in r}
    for r in b:
        if "ns" in r:
            r["ns"] = times[r["name"]] + r["ns"]
    return b


def med(xs):
    return statistics.median(xs)


def ratio(a, b):
    """Median over rounds of a's time / b's time (same process, same round)."""
    return med([x / y for x, y in zip(a["ns"], b["ns"])])


def table(rows):
    return {r["name"]: r for r in rows if "ns" in r}


def measure(build_dir, n, rounds, inc, tol, quick, n_l2):
    """Runs every host benchmark; returns the rows by phase ("l2": the
    portable build on n_l2 contacts, the single calls' sub-contacts in L2)."""
    out = {"load": [os.getloadavg()[0]]}
    # the two builds alternate (two processes each) so that a change of the
    # machine's load falls on both; their rounds are pooled
    for v in VARIANTS:
        out[v] = []
    for half in (rounds - rounds // 2, rounds // 2):
        for v in VARIANTS:
            out[v] = pool(out[v], run(build_dir, v, ["main", n, half, inc, tol]))
    chosen = out["portable"][0]["isa"]
    out["isa"] = {}
    for isa in ISAS[:ISAS.index(chosen)] if chosen in ISAS else ():  # the levels below the chosen one
        out["isa"][isa] = run(build_dir, "portable", ["batch", n, max(3, rounds // 2), inc, tol], isa=isa)
    out["sweep"] = {}
    for mag in SWEEP:
        out["sweep"][mag] = run(build_dir, "portable", ["batch", n // 4, 3, mag, tol])
    out["l2"] = run(build_dir, "portable", ["main", n_l2, rounds, inc, tol])
    out["wp3d"] = run(build_dir, "portable", ["wp3d"] + (["quick"] if quick else []))
    out["load"].append(os.getloadavg()[0])
    return out


def header_targets(by):
    """Issue-12 figures from bench_batch (header kernels at -march=native and
    the portable library's dispatched kernels, timed in the same rounds)."""
    T = []

    def target(what, limit, value, detail):
        T.append({"target": what, "limit": limit, "value": value, "detail": detail,
                  "met": "met" if value <= limit else "not met"})

    soa, aos = by["explicit, error-controlled (default options)"], by["AoS step_batch (ij_step_batch path)"]
    target("structure of arrays (header kernel, -march=native) / its copy-and-add floor", 2.5, soa["floor_ratio"],
           f"{soa['median_ns']:.2f} ns/update (bench_batch)")
    target("arrays of ij_state / structure of arrays (header kernels, same rounds)", 1.3,
           aos["median_ns"] / soa["median_ns"], f"{aos['median_ns']:.2f} vs {soa['median_ns']:.2f} ns/update")
    pairs = (("portable dispatch: SoA step_batch", soa),
             ("portable dispatch: AoS step_batch", aos),
             ("portable dispatch: AoS 3D step3d_batch", by.get("AoS 3D step3d_batch (ij_step3d_batch path)")))
    for name, native in pairs:
        if name in by and native:
            target(f"{name} / the same kernel at -march=native (same rounds)", 1.3,
                   by[name]["median_ns"] / native["median_ns"],
                   f"{by[name]['median_ns']:.2f} vs {native['median_ns']:.2f} ns/update (bench_batch)")
    return T


def figures(h):
    """The per-path rows and the issue-12 targets from measure()'s rows."""
    P, N = table(h["portable"]), table(h["native"])
    checks = next(r for r in h["portable"] if r["bench"] == "host_checks")
    paths = []
    for name, r in P.items():
        floor = P[FLOOR[r["group"]]]
        paths.append({"name": name, "ns": med(r["ns"]), "x_floor": ratio(r, floor), "contacts": r["n"],
                      "native_ns": med(N[name]["ns"]), "native_x_floor": ratio(N[name], N[FLOOR[r["group"]]])})
    by = {p["name"]: p for p in paths}
    b2, b3 = P["ij_step_batch"], P["ij_step3d_batch"]
    T = []

    def target(what, limit, value, detail, reported=False):
        met = "reported" if reported else ("met" if value <= limit else "not met")
        T.append({"target": what, "limit": limit, "value": value, "detail": detail, "met": met})

    target("ij_step3d_batch / ij_step_batch (same contacts)", 2.0, ratio(b3, b2),
           f"{med(b3['ns']):.1f} vs {med(b2['ns']):.1f} ns/update")
    for one, batch, lim in (("ij_step, one contact per call", b2, 3.0), ("ij_step3d, one contact per call", b3, 3.0)):
        target(f"{one.split(',')[0]} / its batch form (per contact)", lim, ratio(P[one], batch),
               f"{med(P[one]['ns']):.1f} vs {med(batch['ns']):.1f} ns/update")
    jm, s3 = P["jmodel run(), one sub-contact per call"], P["ij_step3d, one contact per call"]
    target("jmodel run() / ij_step3d", 1.5, ratio(jm, s3), f"{med(jm['ns']):.1f} vs {med(s3['ns']):.1f} ns/update")
    target("ij_step_batch / copy-and-add over ij_state arrays", 3.0, by["ij_step_batch"]["x_floor"],
           f"floor {med(P[FLOOR['aos']]['ns']):.2f} ns/update")
    target("ij_step3d_batch / copy-and-add over ij_state3d arrays", 3.0, by["ij_step3d_batch"]["x_floor"],
           f"floor {med(P[FLOOR['aos3']]['ns']):.2f} ns/update", reported=True)
    for name in ("ij_step_batch", "ij_step3d_batch"):
        p = by[name]
        target(f"portable (dispatched: {P[name]['isa']}) / native build, {name}", 1.3,
               p["x_floor"] / p["native_x_floor"],
               f"{p['ns']:.2f} vs {p['native_ns']:.2f} ns/update; x floor {p['x_floor']:.2f} vs "
               f"{p['native_x_floor']:.2f} (ratios of the floor-normalized times: separate processes)")
    sw = {mag: table(rows) for mag, rows in h["sweep"].items()}

    def cost(name, group, mag):
        return ratio(sw[mag][name], sw[mag][FLOOR[group]])

    for name, group, fb in (("ij_step_batch", "aos", "fallback"), ("ij_step3d_batch", "aos3", "fallback3d")):
        for mag, lim in ((1e-4, 2.0), (1e-3, 5.0)):
            target(f"{name} at increments {mag:g} mm / at 1e-6 mm", lim,
                   cost(name, group, mag) / cost(name, group, 1e-6),
                   f"{med(sw[mag][name]['ns']):.1f} vs {med(sw[1e-6][name]['ns']):.1f} ns/update; "
                   f"fallback {100 * sw[mag][name][fb]:.3f} % (floor-normalized)")
    target("3D batch, accepted results: max error vs a converged ij_step3d (tol 1e-12) / tol", 1.0,
           checks["err_3d"] / checks["tol"], f"{checks['converged_contacts']} contacts, tol {checks['tol']:g}")
    for d in ("3d", "2d"):
        call = "ij_step3d" if d == "3d" else "ij_step"
        target(f"{d.upper()} batch vs {call} per contact: contacts whose bits differ", 0.0, checks[f"bits_differ_{d}"],
               f"of {checks['contacts']}; {checks[f'zero_increments_differ_{d}']} of them zero increments (the batch "
               f"skips them, the single call steps)", reported=(d == "2d"))
    wp = [r for r in h["wp3d"] if r["bench"] == "wp3d"]
    worst = max(wp, key=lambda r: r["error"] / r["tol"])
    target("3D work-precision panel: error / tol, worst (the 2D panel's limit)", 10.0, worst["error"] / worst["tol"],
           f"{worst['path']}, {worst['increments']} increments, tol {worst['tol']:g} (error {worst['error']:.2e})")
    fd = next(r for r in h["wp3d"] if r["bench"] == "fixed_direction")
    target("3D at a fixed shear direction (30 deg) vs the 2D relation, CND to 2 mm", 1e-12, fd["error"],
           "max mixed-norm difference over 2000 increments")
    return paths, T
