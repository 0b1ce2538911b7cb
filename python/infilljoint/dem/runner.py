"""Runner of the LIGGGHTS companion deck (issue 4, part 1).

Writes the inputs (sample, contact-law properties, driver files), runs
LIGGGHTS as a subprocess (optionally under ``mpirun -np N``), shows progress
and collects the legs as CSV files in the contract layout
``gamma_mm,u_mm,tau_MPa,sigma_MPa`` plus ``index.json`` and ``metadata.json``.

Only the standard library and numpy are used; the compiled core of
infilljoint is not needed here.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

INSTALL_HINT = (
    "LIGGGHTS was not found. On Debian/Ubuntu install it with\n"
    "    sudo apt-get install -y liggghts openmpi-bin\n"
    "(package liggghts = LIGGGHTS-PUBLIC 3.8.0; liggghts-doc and "
    "libliggghts-dev are optional: documentation and headers)."
)

CSV_HEADER = "gamma_mm,u_mm,tau_MPa,sigma_MPa"


# --------------------------------------------------------------------------
# configuration
# --------------------------------------------------------------------------
@dataclass
class Config:
    """Every micro-parameter and run setting; SI units unless stated."""

    n_particles: int = 2500            # all particles incl. the two plate layers
    seed: int = 1
    radii: tuple = (0.5e-3, 0.6e-3, 0.7e-3, 0.8e-3)   # four classes, equal numbers
    density: float = 2650.0
    # Table 1 of the paper
    Y: float = 4.0e9                   # Pa; k_n = 2 Y R_i R_j / (R_i + R_j)
    P: float = 0.04                    # paper value (not usable, see docs)
    P_used: float = 1.0                # k_s / k_n actually used
    phi_micro_deg: float = 37.0
    K_unload: float = 4.0
    beta_r: float = 0.12               # paper value (LIGGGHTS epsd2: k_r = k_n R_eff^2)
    eta_r: float = 1.0                 # paper value
    eta_r_used: float = 0.05           # cap actually used (k_r is 52x the paper's)
    # damping substitute
    restitution: float = 0.2
    # sample preparation
    phi_init: float = 0.25             # random gas the sample starts from
    aspect_y: float = 1.6              # periodic cell height / width
    p_compact: float = 1.0e6           # isotropic confinement of the dense state (Pa)
    p_release: float = 1.0e4           # "near zero" confinement after release (Pa)
    erate_fast: float = 30.0
    phi_fast: float = 0.60
    erate: float = 2.0
    erate_rel: float = 1.0
    relax_steps: int = 5000
    settle_steps: int = 20000          # servo of the top plate to p_release
    plate_factor: float = 1.2          # plate layer thickness / largest diameter
    y_margin: float = 4.0e-3
    dt_factor: float = 0.2             # dt = dt_factor * sqrt(m_min / (K k_n,min))
    skin_factor: float = 0.25          # neighbour skin / smallest radius
    # loading
    inertial_number: float = 1.5e-3    # target I at sigma0 for shear legs
    ctd_rate_factor: float = 0.1       # CTD closing speed / shear speed at 1 MPa
    sigma0_list: tuple = (1.0, 5.0, 10.0, 20.0)      # MPa
    ctd_max: float = 20.0              # MPa
    ctd_unload_to: float = 0.05        # MPa
    gamma_max: float = 5.0             # mm
    cnl_stops: tuple = (0.5, 1.0, 2.0, 4.0)          # mm, on cnl_sigma05
    cns_sigma0: float = 5.0            # MPa
    cns_K: tuple = (5.0, 20.0, 80.0)   # MPa/mm
    cnd_ctd_gamma: float = 2.0         # mm, CND shear stopped here then CTD
    ctd_after_load_to: float = 10.0    # MPa, reloading target after CNL
    ctd_after_cnd_load_factor: float = 1.6   # loading CTD after CND: x sigma_start
    ctd_after_unload_frac: float = 0.2  # unload to this fraction of sigma0
    rate_check_gamma: float = 2.0      # mm, half-rate CNL at 5 MPa up to here
    servo_alpha: float = 0.25          # proportional gain / stability bound
    rest_steps: int = 4000             # plate held after a shear leg / before a branch
    servo_ni: float = 150.0            # integral time, in time steps
    nout: int = 250                    # output (averaging window) in steps
    chunk: int = 500
    thermo_every: int = 20000
    length_scale: object = "auto"     # "auto" (virgin CTD matches the paper) or a float
    smoke: bool = False

    @classmethod
    def smoke_config(cls, **kw):
        c = cls(n_particles=500, smoke=True, sigma0_list=(1.0, 5.0),
                gamma_max=1.5, cnl_stops=(0.5,), cns_K=(20.0,),
                cnd_ctd_gamma=0.5, ctd_max=10.0, ctd_after_load_to=8.0,
                rate_check_gamma=0.5, inertial_number=2.0e-3, relax_steps=3000,
                ctd_rate_factor=0.25, nout=250, chunk=250)
        for k, v in kw.items():
            setattr(c, k, v)
        return c


# --------------------------------------------------------------------------
# LIGGGHTS discovery
# --------------------------------------------------------------------------
def find_liggghts():
    exe = os.environ.get("INFILLJOINT_LIGGGHTS") or shutil.which("liggghts") \
        or shutil.which("lmp_auto")
    return exe


def liggghts_version(exe):
    try:
        out = subprocess.run([exe, "-h"], capture_output=True, text=True,
                             timeout=30).stdout
    except Exception:                       # noqa: BLE001
        return "unknown"
    m = re.search(r"LIGGGHTS \(Version ([^)]*)\)", out) or \
        re.search(r"(LIGGGHTS-PUBLIC [0-9.]+)", out)
    if m:
        return m.group(1).split(",")[0].strip()
    return "unknown"


def deck_dir():
    """The dem/ folder with the .in files (repo checkout or env override)."""
    env = os.environ.get("INFILLJOINT_DEM_DECK")
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "dem" / "prepare.in"
        if cand.exists():
            return cand.parent
    raise FileNotFoundError(
        "cannot find the deck folder dem/ (set INFILLJOINT_DEM_DECK)")


# --------------------------------------------------------------------------
# sample and contact-law inputs
# --------------------------------------------------------------------------
def generate_sample(cfg: Config, path: Path):
    """Random non-overlapping polydisperse gas in a periodic cell."""
    rng = np.random.default_rng(cfg.seed)
    radii = np.asarray(cfg.radii)
    n = cfg.n_particles
    types = np.arange(n) % len(radii)
    rng.shuffle(types)
    r = radii[types]
    vol = np.sum(4.0 / 3.0 * np.pi * r ** 3) / cfg.phi_init
    L = (vol / cfg.aspect_y) ** (1.0 / 3.0)
    box = np.array([L, cfg.aspect_y * L, L])
    pos = np.empty((n, 3))
    placed = 0
    order = np.argsort(-r)                  # big ones first
    for i in order:
        for _ in range(100000):
            p = rng.random(3) * box
            if placed:
                d = pos[:placed] - p
                d -= np.round(d / box) * box
                rr = r[order[:placed]] + r[i]
                if np.any(np.einsum("ij,ij->i", d, d) < rr * rr):
                    continue
            pos[placed] = p
            placed += 1
            break
        else:
            raise RuntimeError("could not place particle; lower phi_init")
    with open(path, "w") as f:
        f.write("infilljoint DEM sample (random gas)\n\n")
        f.write(f"{n} atoms\n{len(radii)} atom types\n\n")
        f.write(f"0 {box[0]:.10g} xlo xhi\n0 {box[1]:.10g} ylo yhi\n"
                f"0 {box[2]:.10g} zlo zhi\n\nAtoms\n\n")
        for k, i in enumerate(order):
            x, y, z = pos[k]
            f.write(f"{k + 1} {types[i] + 1} {2 * r[i]:.10g} {cfg.density:.10g} "
                    f"{x:.10g} {y:.10g} {z:.10g}\n")
    return {"box_initial_m": box.tolist(), "sum_r3": float(np.sum(r ** 3)),
            "n_per_class": np.bincount(types, minlength=len(radii)).tolist()}


def stiffness_matrices(cfg: Config):
    R = np.asarray(cfg.radii)
    Ri, Rj = R[:, None], R[None, :]
    kn = 2.0 * cfg.Y * Ri * cfg.Y * Rj / (cfg.Y * Ri + cfg.Y * Rj)
    # paper: M_lim = eta_r |Fn| (Ri+Rj)/2; epsd2: rmu |Fn| RiRj/(Ri+Rj)
    rmu = cfg.eta_r_used * (Ri + Rj) ** 2 / (2.0 * Ri * Rj)
    return kn, rmu


def write_props(cfg: Config, folder: Path):
    n = len(cfg.radii)
    kn, rmu = stiffness_matrices(cfg)

    def mat(name, M):
        M = np.broadcast_to(M, (n, n))
        vals = " ".join(f"{v:.10g}" for v in M.ravel())
        return f"fix m_{name} all property/global {name} peratomtypepair {n} {vals}\n"

    with open(folder / "props.in", "w") as f:
        f.write("# contact-law properties written by infilljoint.dem\n")
        f.write(mat("LoadingStiffness", kn))
        f.write(mat("UnloadingStiffness", cfg.K_unload))
        f.write(mat("coefficientAdhesionStiffness", 0.0))
        f.write(mat("coefficientRestitution", cfg.restitution))
        f.write(mat("coefficientRollingFriction", rmu))
        f.write(mat("pullOffForce", 0.0))
        f.write(mat("surfaceEnergy", 0.0))
        f.write(mat("betaeff", 0.0))
        f.write("fix m_dex all property/global overlapExponent scalar 1.0\n")
        f.write("fix m_cex all property/global adhesionExponent scalar 1.0\n")
    with open(folder / "fric0.in", "w") as f:
        f.write(mat("coefficientFriction", 0.0))
    with open(folder / "fric.in", "w") as f:
        f.write(mat("coefficientFriction", math.tan(math.radians(cfg.phi_micro_deg))))
    return kn, rmu


def derived(cfg: Config):
    R = np.asarray(cfg.radii)
    kn, _ = stiffness_matrices(cfg)
    m_min = cfg.density * 4.0 / 3.0 * np.pi * R.min() ** 3
    dt = cfg.dt_factor * math.sqrt(m_min / (cfg.K_unload * kn.min()))
    d_mean = 2.0 * R.mean()
    return {"dt": dt, "d_mean": d_mean, "skin": cfg.skin_factor * R.min(),
            "t_plate": cfg.plate_factor * 2.0 * R.max(),
            "kn_mean": float(kn.mean()), "m_min": m_min}


# --------------------------------------------------------------------------
# running LIGGGHTS
# --------------------------------------------------------------------------
def _vars(d):
    out = []
    for k, v in d.items():
        if isinstance(v, str):
            out.append(f"variable {k} string {v}")
        else:
            out.append(f"variable {k} equal {v:.12g}")
    return "\n".join(out) + "\n"


class LiggghtsError(RuntimeError):
    pass


def run_liggghts(exe, driver: Path, workdir: Path, np_procs: int, label: str,
                 progress=None, quiet=False):
    screen = workdir / f"{driver.stem}.screen"
    log = workdir / f"{driver.stem}.log"
    for stale in (screen, log):         # progress must not read an old screen
        stale.unlink(missing_ok=True)
    cmd = [exe, "-in", driver.name, "-log", log.name, "-screen", screen.name]
    if np_procs > 1:
        mpirun = shutil.which("mpirun") or shutil.which("mpiexec")
        if not mpirun:
            raise LiggghtsError("mpirun not found (apt-get install openmpi-bin)")
        extra = []
        try:
            ver = subprocess.run([mpirun, "--version"], capture_output=True,
                                 text=True, timeout=30).stdout
        except Exception:                   # noqa: BLE001
            ver = ""
        if "Open MPI" in ver or "OpenRTE" in ver:
            extra = ["--oversubscribe"]
            if hasattr(os, "geteuid") and os.geteuid() == 0:
                extra.append("--allow-run-as-root")   # containers, CI
        cmd = [mpirun] + extra + ["-np", str(np_procs)] + cmd
    t0 = time.time()
    proc = subprocess.Popen(cmd, cwd=workdir, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    return _Job(proc, screen, label, t0, progress, quiet)


class _Job:
    def __init__(self, proc, screen, label, t0, progress, quiet):
        self.proc, self.screen, self.label, self.t0 = proc, screen, label, t0
        self.progress, self.quiet = progress, quiet
        self.pos = 0
        self.last_print = 0.0
        self.last_line = ""

    def poll(self):
        self._read()
        rc = self.proc.poll()
        if rc is None:
            return None
        self._read()
        err = self.proc.stderr.read() if self.proc.stderr else ""
        text = self.screen.read_text(errors="replace") if self.screen.exists() else ""
        m = re.search(r"^ERROR.*$", text, re.M)
        if rc != 0 or m:
            msg = m.group(0) if m else (err.strip()[-2000:] or f"exit code {rc}")
            raise LiggghtsError(f"{self.label}: LIGGGHTS failed: {msg} "
                                f"(see {self.screen})")
        return time.time() - self.t0

    def _read(self):
        if not self.screen.exists():
            return
        with open(self.screen, errors="replace") as f:
            f.seek(self.pos)
            chunk = f.read()
            self.pos = f.tell()
        for line in chunk.splitlines():
            if line.startswith(("PHASE", "LEGSTART", "LEGEND")):
                if not self.quiet:
                    print(f"[{self.label}] {line}", flush=True)
            elif line.startswith("PROGRESS"):
                self.last_line = line
        now = time.time()
        if self.last_line and now - self.last_print > 20 and not self.quiet:
            self.last_print = now
            print(f"[{self.label}] {self._pct(self.last_line)}", flush=True)

    @staticmethod
    def _pct(line):
        m = re.search(r"PROGRESS (\S+) gamma=(\S+) target=(\S+)", line)
        if m:
            g, t = float(m.group(2)), float(m.group(3))
            return f"{m.group(1)}: gamma {g * 1e3:.3f} / {t * 1e3:.3f} mm " \
                   f"({100 * g / t if t else 0:.0f}%)"
        m = re.search(r"PROGRESS (\S+) sigma=(\S+) target=(\S+)", line)
        if m:
            s, t = float(m.group(2)), float(m.group(3))
            return f"{m.group(1)}: sigma {s / 1e6:.3f} -> {t / 1e6:.3f} MPa"
        return line[len("PROGRESS "):]


# --------------------------------------------------------------------------
# the plan: branches of legs
# --------------------------------------------------------------------------
@dataclass
class Leg:
    name: str              # output file stem
    kind: str              # CTD / CND / CNL / CNS
    params: dict
    restart_out: str | None = None
    part: int = 0          # >0: continuation chunk of the same output file


@dataclass
class Branch:
    name: str
    restart_in: str
    legs: list = field(default_factory=list)
    after: str | None = None        # branch that writes restart_in


def sig_tag(s):
    return f"sigma{s:02.0f}" if float(s).is_integer() else f"sigma{s:g}"


PAPER_VIRGIN_CTD = ((0.0, 0.0), (1.0, 0.07), (5.0, 0.21), (10.0, 0.35), (20.0, 0.58))
"""(sigma MPa, u mm) of the paper's DEM virgin CTD (caption of its Figure 5)."""


def paper_u_at(sig_MPa):
    s, u = zip(*PAPER_VIRGIN_CTD)
    return float(np.interp(sig_MPa, s, u))


def build_plan(cfg: Config, dv: dict, H: float, lam: float = 1.0, only=None):
    """Branches and legs; velocities from the target inertial number.

    Displacement targets are given in the paper's (scaled) mm and divided by
    the length scale ``lam`` to get DEM metres; ``only='virgin'`` returns the
    virgin branch alone, ``only='rest'`` everything else."""
    I = cfg.inertial_number
    rho = cfg.density
    d = dv["d_mean"]

    def v_shear(sig_MPa):
        gdot = I / (d * math.sqrt(rho / (sig_MPa * 1e6)))
        return gdot * H

    v_comp = cfg.ctd_rate_factor * v_shear(1.0)
    mm = 1e-3 / lam          # one paper millimetre in DEM metres
    gmax = cfg.gamma_max * mm
    branches = []
    virgin = Branch("virgin", "virgin.restart")
    sig_targets = sorted(set(list(cfg.sigma0_list) + [cfg.cns_sigma0]))
    part = 0
    for s in sig_targets:
        virgin.legs.append(Leg("ctd_virgin_load", "CTD",
                               dict(dir=1, sig_stop=s * 1e6, v_comp=v_comp),
                               restart_out=f"s_{sig_tag(s)}.restart", part=part))
        part += 1
    if cfg.ctd_max > sig_targets[-1]:
        virgin.legs.append(Leg("ctd_virgin_load", "CTD",
                               dict(dir=1, sig_stop=cfg.ctd_max * 1e6, v_comp=v_comp),
                               part=part))
    virgin.legs.append(Leg("ctd_virgin_unload", "CTD",
                           dict(dir=-1, sig_stop=cfg.ctd_unload_to * 1e6, v_comp=v_comp)))
    branches.append(virgin)

    def shear_branch(kind, servo, s, stops):
        """A CND or CNL shear from sigma0 = s to gamma_max, pausing (and
        saving a restart) at each stop below it."""
        st = sig_tag(s)
        tag = f"{kind.lower()}_{st}"
        b = Branch(tag, f"s_{st}.restart", after="virgin")
        g_list = [g for g in stops if g < cfg.gamma_max] + [cfg.gamma_max]
        for k, g in enumerate(g_list):
            b.legs.append(Leg(tag, kind,
                              dict(servo=servo, k_cns=0.0, sig0=s * 1e6,
                                   v_shear=v_shear(s), gam_stop=g * mm),
                              restart_out=(f"{tag}_g{g:g}.restart"
                                           if g != cfg.gamma_max else None),
                              part=k))
        return b

    for s in cfg.sigma0_list:
        first = s == cfg.cns_sigma0  # the branches the CTD-after-shear legs start from
        branches.append(shear_branch("CND", 0, s, [cfg.cnd_ctd_gamma] if first else []))
        branches.append(shear_branch("CNL", 1, s, list(cfg.cnl_stops) if first else []))
    s = cfg.cns_sigma0
    st = sig_tag(s)
    for K in cfg.cns_K:
        b = Branch(f"cns_{st}_K{K:g}", f"s_{st}.restart", after="virgin")
        b.legs.append(Leg(f"cns_{st}_K{K:g}", "CNS",
                          dict(servo=1, k_cns=K * 1e6 / mm, sig0=s * 1e6,
                               v_shear=v_shear(s), gam_stop=gmax, K_MPa_mm=K)))
        branches.append(b)
    # CTD after CNL shears
    for g in cfg.cnl_stops:
        if g >= cfg.gamma_max:
            continue
        b = Branch(f"ctd_after_cnl_{st}_gamma{g:g}", f"cnl_{st}_g{g:g}.restart",
                   after=f"cnl_{st}")
        stem = f"ctd_after_cnl_{st}_gamma{g:g}"
        b.legs.append(Leg(stem + "_unload", "CTD",
                          dict(dir=-1, sig_stop=cfg.ctd_after_unload_frac * s * 1e6,
                               v_comp=v_comp)))
        b.legs.append(Leg(stem + "_reload", "CTD",
                          dict(dir=1, sig_stop=cfg.ctd_after_load_to * 1e6,
                               v_comp=v_comp)))
        branches.append(b)
    # CND shear then loading CTD then unloading CTD
    g = cfg.cnd_ctd_gamma
    if g < cfg.gamma_max:
        stem = f"ctd_after_cnd_{st}_gamma{g:g}"
        b = Branch(stem, f"cnd_{st}_g{g:g}.restart", after=f"cnd_{st}")
        # the CND has raised sigma already: load by a factor (negative target)
        b.legs.append(Leg(stem + "_load", "CTD",
                          dict(dir=1, sig_stop=-cfg.ctd_after_cnd_load_factor,
                               v_comp=v_comp)))
        b.legs.append(Leg(stem + "_unload", "CTD",
                          dict(dir=-1, sig_stop=cfg.ctd_after_unload_frac * s * 1e6,
                               v_comp=v_comp)))
        branches.append(b)
    # rate check: the same CNL at half the shear rate
    b = Branch(f"ratecheck_cnl_{st}_half", f"s_{st}.restart", after="virgin")
    b.legs.append(Leg(f"ratecheck_cnl_{st}_halfrate", "CNL",
                      dict(servo=1, k_cns=0.0, sig0=s * 1e6,
                           v_shear=0.5 * v_shear(s),
                           gam_stop=cfg.rate_check_gamma * mm)))
    branches.append(b)
    if only == "virgin":
        branches = branches[:1]
    elif only == "rest":
        branches = branches[1:]
    return branches, {"v_comp": v_comp,
                      "v_shear": {f"{x:g}": v_shear(x) for x in
                                  sorted(set(list(cfg.sigma0_list) + [s]))}}


def write_branch_driver(cfg, dv, branch: Branch, work: Path, common: dict,
                        servo_gains):
    lines = [_vars(dict(common, restart_in=branch.restart_in)),
             "include ${dem_dir}/branch.in\n"]
    if "_g" in branch.restart_in:
        # the state was saved in the middle of a shear: rest first (plate held)
        lines.append("velocity ctrl set 0 0 0 units box\n"
                     "fix hold_top top move linear 0 0 0 units box\n"
                     f"run {cfg.rest_steps}\nunfix hold_top\n")
    last_part = {}
    for leg in branch.legs:
        last_part[leg.name] = leg.part
    for leg in branch.legs:
        raw = f"raw_{leg.name}_{leg.part}.txt"
        (work / raw).unlink(missing_ok=True)
        p = dict(leg.params)
        v = {"leg": f"{leg.name}:{leg.part}", "raw_file": raw,
             "nout": cfg.nout, "chunk": cfg.chunk}
        if leg.kind == "CTD":
            v.update(v_comp=p["v_comp"], dir=p["dir"], sig_stop=p["sig_stop"])
            lines.append(_vars(v) + "include ${dem_dir}/leg_ctd.in\n")
        else:
            v.update(v_shear=p["v_shear"], gam_stop=p["gam_stop"],
                     servo=p["servo"], sig0=p["sig0"], k_cns=p["k_cns"],
                     kp=servo_gains["kp"], ki=servo_gains["ki"],
                     rest_steps=(cfg.rest_steps if leg.part == last_part[leg.name]
                                 else 0))
            lines.append(_vars(v) + "include ${dem_dir}/leg_shear.in\n")
        if leg.restart_out:
            lines.append(f"write_restart {leg.restart_out}\n")
    path = work / f"br_{branch.name}.in"
    path.write_text("".join(lines))
    return path


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------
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
            prev = leg.name if leg.part == 0 or prev != leg.name else prev
            prev = leg.name
    index = []
    series = {}
    for name, info in files.items():
        arrs, ext = [], []
        for leg in info["legs"]:
            raw = work / f"raw_{leg.name}_{leg.part}.txt"
            if not raw.exists():
                continue
            a, e = read_raw(raw)
            if arrs:           # continuation chunk: its start row repeats the end
                a, e = a[1:], e[1:]
            arrs.append(a)
            ext.append(e)
        if not arrs:
            continue
        A = np.vstack(arrs)
        E = np.concatenate(ext)
        series[name] = (A, E, info)
        A = A.copy()
        A[:, :2] *= lam                      # DEM metres -> paper-scaled metres
        series[name] = (A, E, info)
        conv = np.column_stack([A[:, 0] * 1e3, A[:, 1] * 1e3, A[:, 2] / 1e6,
                                A[:, 3] / 1e6])
        with open(out / f"{name}.csv", "w") as f:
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
        entry["before"] = _history(info, files)
        if leg0.kind == "CTD":
            entry["direction"] = "loading" if leg0.params["dir"] > 0 else "unloading"
        index.append(entry)
    return index, series


def _history(info, files):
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


def rest_report(work: Path):
    """Change of tau and sigma while the plate is held after each shear leg."""
    out = {}
    pat0 = re.compile(r"^REST0 (\S+) tau=(\S+) sig=(\S+)$", re.M)
    pat1 = re.compile(r"^REST1 (\S+) tau=(\S+) sig=(\S+)$", re.M)
    for scr in sorted(work.glob("br_*.screen")):
        text = scr.read_text(errors="replace")
        before = {m[0]: (float(m[1]), float(m[2])) for m in pat0.findall(text)}
        for name, t1, s1 in pat1.findall(text):
            if name not in before:
                continue
            t0, s0 = before[name]
            t1, s1 = float(t1), float(s1)
            out[name.split(":")[0]] = {
                "tau_before_MPa": t0 / 1e6, "tau_after_MPa": t1 / 1e6,
                "sigma_before_MPa": s0 / 1e6, "sigma_after_MPa": s1 / 1e6,
                "dtau_over_sigma": (t1 - t0) / max(s0, 1.0),
                "dsigma_over_sigma": (s1 - s0) / max(s0, 1.0)}
    return out


def quasi_static_report(cfg, dv, H, plan_v, series, work=None):
    rep = {}
    # servo tracking on CNL / CNS legs (averaged rows, after the first 5%)
    track = {}
    for name, (A, E, info) in series.items():
        kind = info["legs"][0].kind
        if kind in ("CNL", "CNS"):
            ok = ~np.isnan(E)
            if ok.sum() < 3:
                continue
            sig, tgt, gam = A[ok, 3], E[ok], A[ok, 0]
            sel = gam > gam.min() + 0.05 * (gam.max() - gam.min())
            rel = np.abs(sig[sel] - tgt[sel]) / np.maximum(tgt[sel], 1.0)
            track[name] = {"max_rel_error": float(rel.max()),
                           "rms_rel_error": float(np.sqrt(np.mean(rel ** 2))),
                           "mean_rel_error": float(np.mean((sig[sel] - tgt[sel])
                                                           / np.maximum(tgt[sel], 1.0)))}
    rep["servo_tracking"] = track
    # CND: drift of u
    drift = {}
    for name, (A, E, info) in series.items():
        if info["legs"][0].kind == "CND":
            drift[name] = {"u_drift_mm": float(np.max(np.abs(A[:, 1] - A[0, 1])) * 1e3)}
    rep["cnd_u_drift"] = drift
    rep["rest"] = rest_report(work) if work is not None else {}
    # inertial numbers
    I = {}
    d = dv["d_mean"]
    for name, (A, E, info) in series.items():
        leg = info["legs"][0]
        if leg.kind == "CTD":
            v = leg.params["v_comp"]
            rate = v / H
        else:
            v = leg.params["v_shear"]
            rate = v / H
        sig = A[:, 3]
        sig_ref = max(np.median(sig[sig > 0]) if np.any(sig > 0) else 0, 1.0)
        smin = max(np.percentile(sig, 5), 1.0) if leg.kind != "CTD" else \
            max(np.min(sig[sig > 0.2e6]) if np.any(sig > 0.2e6) else 0.2e6, 1.0)
        I[name] = {"rate_1_per_s": rate,
                   "I_median": rate * d * math.sqrt(cfg.density / sig_ref),
                   "I_max": rate * d * math.sqrt(cfg.density / smin)}
    rep["inertial_number"] = I
    # rate check
    st = sig_tag(cfg.cns_sigma0)
    a = series.get(f"cnl_{st}")
    b = series.get(f"ratecheck_cnl_{st}_halfrate")
    if a and b:
        A, B = a[0], b[0]
        gmax = min(A[:, 0].max(), B[:, 0].max())
        g = np.linspace(0.1 * gmax, gmax, 50)
        ta = np.interp(g, A[:, 0], A[:, 2])
        tb = np.interp(g, B[:, 0], B[:, 2])
        ua = np.interp(g, A[:, 0], A[:, 1])
        ub = np.interp(g, B[:, 0], B[:, 1])
        sig0 = cfg.cns_sigma0 * 1e6
        rep["rate_halving"] = {
            "path": f"cnl_{st}", "gamma_range_mm": [0.1 * gmax * 1e3, gmax * 1e3],
            "max_dtau_over_sigma0": float(np.max(np.abs(ta - tb)) / sig0),
            "rms_dtau_over_sigma0": float(np.sqrt(np.mean((ta - tb) ** 2)) / sig0),
            "max_du_mm": float(np.max(np.abs(ua - ub)) * 1e3),
            "u_range_mm": float((ua.max() - ua.min()) * 1e3)}
    # virgin CTD: sigma at the paper's u values
    v = series.get("ctd_virgin_load")
    if v:
        A = v[0]
        order = np.argsort(A[:, 1])
        rep["virgin_ctd_sigma_at_u"] = {
            f"{uu:g}": float(np.interp(uu * 1e-3, A[order, 1], A[order, 3]) / 1e6)
            for uu in (0.07, 0.21, 0.35, 0.58)}
        rep["virgin_ctd_u_at_sigma"] = {}
        sig = A[:, 3]
        for s in (1, 5, 10, 20):
            idx = np.nonzero(sig >= s * 1e6)[0]
            if len(idx):
                rep["virgin_ctd_u_at_sigma"][str(s)] = float(A[idx[0], 1] * 1e3)
    # friction angles
    phis = {}
    for name, (A, E, info) in series.items():
        kind = info["legs"][0].kind
        if kind in ("CNL", "CND", "CNS") and not name.startswith("ratecheck"):
            ok = A[:, 3] > 0.05e6
            if ok.sum() < 3:
                continue
            x = A[ok, 2] / A[ok, 3]
            entry = {"phi_m_max_deg": float(math.degrees(math.atan(x.max())))}
            tail = A[ok][A[ok, 0] > A[:, 0].max() - 1e-3]   # last mm
            if len(tail):
                entry["phi_m_last_mm_deg"] = float(math.degrees(math.atan(
                    np.mean(tail[:, 2] / tail[:, 3]))))
            if kind == "CND":
                # contractant-dilatant transition: minimum of sigma
                i = int(np.argmin(A[:, 3]))
                entry["transition_gamma_mm"] = float(A[i, 0] * 1e3)
                entry["transition_tau_over_sigma"] = float(A[i, 2] / A[i, 3]) \
                    if A[i, 3] > 0 else None
                entry["transition_phi_deg"] = float(math.degrees(math.atan(
                    A[i, 2] / A[i, 3]))) if A[i, 3] > 0 else None
            if kind == "CNL":
                i = int(np.argmax(A[:, 1]))      # maximum closure
                entry["transition_gamma_mm"] = float(A[i, 0] * 1e3)
                entry["transition_phi_deg"] = float(math.degrees(math.atan(
                    A[i, 2] / A[i, 3])))
                entry["dilation_mm"] = float((A[i, 1] - A[-1, 1]) * 1e3)
            phis[name] = entry
    rep["friction"] = phis
    return rep


# --------------------------------------------------------------------------
# main driver
# --------------------------------------------------------------------------
def parse_state(screen: Path):
    text = screen.read_text(errors="replace")
    m = re.findall(r"^STATE (.*)$", text, re.M)
    if not m:
        raise LiggghtsError(f"no STATE line in {screen}")
    st = {}
    for kv in m[-1].split():
        k, v = kv.split("=")
        st[k] = float(v)
    return st


def _with_prerequisites(branches, names):
    """The named branches and the ones they start from, in plan order."""
    by = {b.name: b for b in branches}
    keep, todo = set(), list(names)
    while todo:
        n = todo.pop()
        if n not in by:
            raise LiggghtsError(f"unknown branch {n!r}; branches: {sorted(by)}")
        keep.add(n)
        if by[n].after in by:
            todo.append(by[n].after)
    return [b for b in branches if b.name in keep]


def _run_branches(exe, cfg, dv, branches, work, common, gains, np_procs, jobs,
                  quiet, times):
    drivers = {b.name: write_branch_driver(cfg, dv, b, work, common, gains)
               for b in branches}
    names = {b.name for b in branches}
    done, running, pending = set(), {}, list(branches)
    while pending or running:
        for b in list(pending):
            if len(running) >= jobs:
                break
            if b.after is None or b.after not in names or b.after in done:
                pending.remove(b)
                running[b.name] = run_liggghts(exe, drivers[b.name], work, np_procs,
                                               b.name, quiet=quiet)
        for name, j in list(running.items()):
            wt = j.poll()
            if wt is not None:
                times[name] = wt
                done.add(name)
                del running[name]
                print(f"[{name}] finished in {wt:.0f} s "
                      f"({len(done)}/{len(branches)} branches)", flush=True)
        time.sleep(1)


def read_raw_many(work, branch, name):
    arrs, ext = [], []
    for leg in branch.legs:
        if leg.name != name:
            continue
        a, e = read_raw(work / f"raw_{leg.name}_{leg.part}.txt")
        if arrs:
            a, e = a[1:], e[1:]
        arrs.append(a)
        ext.append(e)
    return np.vstack(arrs), np.concatenate(ext)


def length_scale(cfg, A):
    """Factor from DEM lengths to the paper's length convention.

    The mechanical response of the contact law (k_n proportional to R) is
    independent of the grain size in terms of strain, and the paper gives
    neither its grain sizes nor its gouge thickness, so one length scale is
    free: it is fixed by making the virgin CTD reach sigma_ref = ctd_max at
    the paper's u (0.58 mm at 20 MPa).  Both u and gamma are scaled by it."""
    if cfg.length_scale != "auto":
        lam = float(cfg.length_scale)
        return lam, {"rule": "fixed by configuration"}
    sig = A[:, 3]
    s_ref = cfg.ctd_max * 1e6
    idx = np.nonzero(sig >= s_ref)[0]
    if len(idx) == 0:
        s_ref = float(sig.max())
        idx = [int(np.argmax(sig))]
    i = int(idx[0])
    if i > 0:
        u_dem = float(np.interp(s_ref, sig[i - 1:i + 1], A[i - 1:i + 1, 1]))
    else:
        u_dem = float(A[i, 1])
    u_paper = paper_u_at(s_ref / 1e6) * 1e-3
    lam = u_paper / u_dem
    return lam, {"rule": f"virgin CTD: u = {u_paper * 1e3:.3g} mm at "
                         f"sigma = {s_ref / 1e6:.3g} MPa as in the paper's DEM",
                 "u_dem_m": u_dem, "u_paper_m": u_paper, "sigma_ref_Pa": s_ref}


def run_all(cfg: Config, out: Path, np_procs=1, jobs=1, keep_work=False,
            quiet=False, resume=False, only_branches=None):
    exe = find_liggghts()
    if not exe:
        print(INSTALL_HINT, file=sys.stderr)
        return 2
    version = liggghts_version(exe)
    deck = deck_dir()
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    work = out / "work"
    work.mkdir(exist_ok=True)
    t_start = time.time()
    dv = derived(cfg)
    print(f"infilljoint dem: LIGGGHTS {version} ({exe}); {cfg.n_particles} particles, "
          f"seed {cfg.seed}, dt {dv['dt']:.3g} s; output {out}", flush=True)
    t_files = (work / "props.in").stat().st_mtime if (resume and (work / "props.in").exists()) else None
    smp = generate_sample(cfg, work / "sample.data")
    write_props(cfg, work)
    if t_files is not None:
        os.utime(work / "props.in", (t_files, t_files))
    common = {"props_file": "props.in", "fric_file": "fric.in",
              "dem_dir": str(deck), "dt": dv["dt"], "skin": dv["skin"],
              "thermo_every": cfg.thermo_every}
    # servo gains from the stiffness of the plate/gouge contact layer
    n_c_per_area = 1.0 / dv["d_mean"] ** 2
    kw = n_c_per_area * cfg.K_unload * dv["kn_mean"]          # Pa per m
    kp = cfg.servo_alpha / (dv["dt"] * kw)
    ki = kp / cfg.servo_ni
    gains = {"kp": kp, "ki": ki, "K_wall_est_Pa_per_m": kw}
    # ---- preparation -------------------------------------------------------
    prep = work / "prepare_driver.in"
    prep.write_text(_vars(dict(common, data_file="sample.data", fric0_file="fric0.in",
                               p_compact=cfg.p_compact, p_release=cfg.p_release,
                               erate=cfg.erate, erate_fast=cfg.erate_fast,
                               phi_fast=cfg.phi_fast, erate_rel=cfg.erate_rel,
                               relax_steps=cfg.relax_steps, chunk=cfg.chunk,
                               sum_r3=smp["sum_r3"], released_file="released.restart"))
                    + "include ${dem_dir}/prepare.in\n")
    plates = work / "plates_driver.in"
    plates.write_text(_vars(dict(common, released_file="released.restart",
                                 p_release=cfg.p_release, relax_steps=cfg.relax_steps,
                                 t_plate=dv["t_plate"], y_margin=cfg.y_margin,
                                 d_ctrl=0.2 * min(cfg.radii), sum_r3=smp["sum_r3"],
                                 kp=kp, ki=ki, settle_steps=cfg.settle_steps,
                                 restart_file="virgin.restart"))
                      + "include ${dem_dir}/plates.in\n")
    print("phase 1/3: sample preparation (compaction, friction, release, plates)",
          flush=True)
    t_prep = 0.0
    for drv, label in ((prep, "prepare"), (plates, "plates")):
        if label == "prepare" and resume and (work / "released.restart").exists():
            print("[prepare] reusing released.restart", flush=True)
            scr = work / "prepare_driver.screen"
            if scr.exists() and (work / "props.in").exists():
                # wall time of the earlier run, from file times
                t_prep += scr.stat().st_mtime - (work / "props.in").stat().st_mtime
            continue
        if label == "plates" and resume and (work / "virgin.restart").exists() \
                and (work / "plates_driver.screen").exists() \
                and "STATE " in (work / "plates_driver.screen").read_text(errors="replace"):
            print("[plates] reusing virgin.restart", flush=True)
            try:
                t_prep += ((work / "plates_driver.screen").stat().st_mtime
                           - (work / "prepare_driver.screen").stat().st_mtime)
            except OSError:
                pass
            continue
        job = run_liggghts(exe, drv, work, np_procs, label, quiet=quiet)
        while (wt := job.poll()) is None:
            time.sleep(2)
        t_prep += wt
    st = parse_state(work / "plates_driver.screen")
    # gouge thickness: distance of the plate centroids minus one plate
    # thickness (each centroid lies about t_plate/2 behind its inner face)
    H = st["yc"] - st["ycbot"] - dv["t_plate"]
    S = st["lx"] * st["lz"]
    common.update(xc0=st["xc"], yc0=st["yc"])
    # ---- paths -------------------------------------------------------------
    # the virgin CTD runs first: it fixes the length scale (see docs/dem.md)
    virgin, pv = build_plan(cfg, dv, H, 1.0, only="virgin")
    print(f"phase 2/3: virgin CTD (gouge thickness {H * 1e3:.2f} mm, "
          f"plate {S * 1e6:.1f} mm^2)", flush=True)
    times = {}
    _run_branches(exe, cfg, dv, virgin, work, common, gains, np_procs, 1, quiet, times)
    A, _ = read_raw_many(work, virgin[0], "ctd_virgin_load")
    lam, lam_info = length_scale(cfg, A)
    print(f"length scale: DEM x {lam:.4g} = paper mm convention "
          f"({lam_info['rule']})", flush=True)
    rest, pv = build_plan(cfg, dv, H, lam, only="rest")
    all_rest = rest
    if only_branches:
        rest = _with_prerequisites(rest, only_branches)
    print(f"phase 3/3: {len(rest)} branches of loading paths, {jobs} at a time",
          flush=True)
    _run_branches(exe, cfg, dv, rest, work, common, gains, np_procs, jobs, quiet, times)
    branches = virgin + all_rest
    index, series = collect(branches, work, out, lam)
    qs = quasi_static_report(cfg, dv, H, pv, series, work)
    wall = time.time() - t_start
    if only_branches and (out / "metadata.json").exists():
        # partial re-run: keep the wall times of the branches not re-run
        old = json.loads((out / "metadata.json").read_text())
        times = dict(old.get("wall_time_branches_s", {}), **times)
        wall = sum(times.values()) + t_prep
        partial = {"rerun_branches": sorted(set(only_branches)),
                   "previous_wall_time_s": old.get("wall_time_s")}
    else:
        partial = None
    kn, rmu = stiffness_matrices(cfg)
    meta = {
        "generator": "infilljoint.dem (python -m infilljoint.dem run)",
        "liggghts_version": version, "liggghts_executable": exe,
        "mpi_processes": np_procs, "parallel_branches": jobs,
        "host": platform.node(), "python": platform.python_version(),
        "wall_time_s": wall, "wall_time_prepare_s": t_prep,
        "wall_time_branches_s": times,
        "config": asdict(cfg),
        "length_scale": dict(lam_info, factor=lam),
        "derived": dict(dv, kn_matrix_N_per_m=kn.tolist(),
                        rolling_coefficient_matrix=rmu.tolist(),
                        servo=gains, velocities_m_per_s=pv),
        "sample": dict(smp, virgin_state=st, gouge_thickness_m=H,
                       plate_area_m2=S,
                       n_gouge=int(st["ngouge"]), n_plate_top=int(st["ntop"]),
                       n_plate_bottom=int(st["nbot"]),
                       periodic_cell=prepare_figures(work)),
        "units": {"csv": "mm and MPa (the deck runs in SI, physical size: "
                         "no length scaling)",
                  "signs": "sigma>0 compression, u>0 closure, tau>0 and gamma>0 "
                           "in the shear direction (paper eq. 20)"},
        "quasi_static": qs,
    }
    if partial:
        meta["partial_rerun"] = partial
    (out / "metadata.json").write_text(json.dumps(meta, indent=1))
    (out / "index.json").write_text(json.dumps(index, indent=1))
    print(f"wrote {len(index)} CSV files, index.json and metadata.json to {out} "
          f"in {wall:.0f} s", flush=True)
    _summary(qs)
    if not keep_work:
        # the sample restarts stay (for --resume); the branch restarts go
        for p in work.glob("*.restart"):
            if p.name not in ("released.restart", "virgin.restart"):
                p.unlink()
    return 0


def prepare_figures(work: Path):
    """Pressure and solid fraction of the periodic cell at the end of each stage."""
    res = {}
    scr = work / "prepare_driver.screen"
    if not scr.exists():
        return res
    text = scr.read_text(errors="replace")
    for key in ("compaction_relaxed", "release_relaxed"):
        m = re.findall(rf"^PROGRESS {key} p=(\S+) phi=(\S+)$", text, re.M)
        if m:
            res[key] = {"pressure_Pa": float(m[-1][0]), "solid_fraction": float(m[-1][1])}
    return res


def recollect(out: Path):
    """Rebuild index.json and the checks of metadata.json from OUT/work."""
    out = Path(out).resolve()
    meta = json.loads((out / "metadata.json").read_text())
    cfg = Config()
    for k, v in meta["config"].items():
        if hasattr(cfg, k):
            setattr(cfg, k, tuple(v) if isinstance(getattr(cfg, k), tuple) else v)
    dv = derived(cfg)
    H = meta["sample"]["gouge_thickness_m"]
    lam = meta["length_scale"]["factor"]
    virgin, _ = build_plan(cfg, dv, H, 1.0, only="virgin")
    rest, pv = build_plan(cfg, dv, H, lam, only="rest")
    if only_branches:
        _with_prerequisites(rest, only_branches)  # checks the names
    branches = virgin + rest
    index, series = collect(branches, out / "work", out, lam)
    meta["quasi_static"] = quasi_static_report(cfg, dv, H, pv, series, out / "work")
    meta["sample"]["periodic_cell"] = prepare_figures(out / "work")
    meta["sample"].pop("solid_fraction_after_release", None)
    (out / "metadata.json").write_text(json.dumps(meta, indent=1))
    (out / "index.json").write_text(json.dumps(index, indent=1))
    print(f"re-collected {len(index)} CSV files in {out}")
    _summary(meta["quasi_static"])
    return 0


def _summary(qs):
    v = qs.get("virgin_ctd_sigma_at_u")
    if v:
        print("virgin CTD sigma (MPa) at u = 0.07/0.21/0.35/0.58 mm: " +
              " / ".join(f"{v[k]:.2f}" for k in v))
    t = qs.get("servo_tracking", {})
    if t:
        print("servo max rel. error: " + ", ".join(
            f"{k} {100 * x['max_rel_error']:.2f}%" for k, x in t.items()))
    r = qs.get("rate_halving")
    if r:
        print(f"rate halving: max |dtau|/sigma0 = {r['max_dtau_over_sigma0']:.3f}")


def check(argv=None):
    exe = find_liggghts()
    if not exe:
        print(INSTALL_HINT, file=sys.stderr)
        return 2
    print(f"liggghts: {exe}")
    print(f"version: {liggghts_version(exe)}")
    mpirun = shutil.which("mpirun") or shutil.which("mpiexec")
    print(f"mpirun: {mpirun or 'not found (only --np 1 possible)'}")
    try:
        deck = deck_dir()
        print(f"deck: {deck}")
    except FileNotFoundError as e:
        print(str(e), file=sys.stderr)
        return 2
    # a tiny run proves the contact-law combination is available
    import tempfile
    with tempfile.TemporaryDirectory() as td:
        td = Path(td)
        cfg = Config(n_particles=40, phi_init=0.1)
        generate_sample(cfg, td / "sample.data")
        write_props(cfg, td)
        (td / "t.in").write_text(
            "units si\natom_style granular\natom_modify map array\n"
            "boundary p p p\nnewton off\ncommunicate single vel yes\n"
            "hard_particles yes\nread_data sample.data\nneighbor 1e-4 bin\n"
            "include props.in\ninclude fric.in\n"
            f"include {deck}/common.in\ntimestep 1e-7\nfix i all nve/sphere\nrun 10\n")
        r = subprocess.run([exe, "-in", "t.in", "-log", "none", "-screen", "s.txt"],
                           cwd=td, capture_output=True, text=True)
        txt = (td / "s.txt").read_text(errors="replace") if (td / "s.txt").exists() else ""
        if r.returncode != 0 or "ERROR" in txt:
            m = re.search(r"^ERROR.*$", txt, re.M)
            print("contact law test FAILED: " + (m.group(0) if m else r.stderr[-500:]),
                  file=sys.stderr)
            return 1
    print("contact law test: ok (edinburgh/stiffness + history + epsd2)")
    return 0


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="infilljoint dem",
                                 description="LIGGGHTS companion deck of the joint model")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="prepare the sample and run all loading paths")
    r.add_argument("--out", default="dem_out", help="output folder (CSV, JSON)")
    r.add_argument("--np", type=int, default=1, help="MPI processes per LIGGGHTS run")
    r.add_argument("--jobs", type=int, default=1,
                   help="independent branches run at the same time")
    r.add_argument("--smoke", action="store_true", help="small, short version (CI)")
    r.add_argument("--seed", type=int, default=None)
    r.add_argument("--particles", type=int, default=None)
    r.add_argument("--keep-work", action="store_true", help="keep restart files")
    r.add_argument("--quiet", action="store_true")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a Config field (expert use; recorded in metadata)")
    r.add_argument("--only", default=None, metavar="BRANCH[,BRANCH]",
                   help="with --resume: re-run these branches (and the ones they "
                        "start from); the other legs are collected from OUT/work")
    r.add_argument("--resume", action="store_true",
                   help="reuse work/released.restart of an earlier run in --out")
    sub.add_parser("check", help="check that LIGGGHTS and the deck are usable")
    c = sub.add_parser("collect", help="rebuild CSV/JSON from OUT/work of a run")
    c.add_argument("--out", default="dem_out")
    a = ap.parse_args(argv)
    if a.cmd == "check":
        return check()
    if a.cmd == "collect":
        return recollect(Path(a.out))
    cfg = Config.smoke_config() if a.smoke else Config()
    if a.seed is not None:
        cfg.seed = a.seed
    if a.particles is not None:
        cfg.n_particles = a.particles
    for item in a.set:
        key, _, val = item.partition("=")
        if not hasattr(cfg, key):
            ap.error(f"unknown Config field {key!r}")
        old = getattr(cfg, key)
        if isinstance(old, tuple):
            val = tuple(float(x) for x in val.split(","))
        elif isinstance(old, bool):
            val = val.lower() in ("1", "true", "yes")
        elif isinstance(old, int):
            val = int(val)
        elif isinstance(old, float):
            val = float(val)
        setattr(cfg, key, val)
    try:
        return run_all(cfg, Path(a.out), np_procs=a.np, jobs=a.jobs,
                       keep_work=a.keep_work, quiet=a.quiet, resume=a.resume,
                       only_branches=(a.only.split(",") if a.only else None))
    except LiggghtsError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
