"""The sample: the random gas LIGGGHTS starts from, the contact-law property
files, and the state of the prepared sample read back from the screen."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..outputs import atomic_output
from .config import Config, rolling_stiffness_ratio, stiffness_matrices
from .liggghts import LiggghtsError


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
    with atomic_output(path) as tmp, tmp.open("w") as f:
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


def write_props(cfg: Config, folder: Path):
    n = len(cfg.radii)
    kn, rmu = stiffness_matrices(cfg)

    def mat(name, M):
        M = np.broadcast_to(M, (n, n))
        vals = " ".join(f"{v:.10g}" for v in M.ravel())
        return f"fix m_{name} all property/global {name} peratomtypepair {n} {vals}\n"

    with atomic_output(folder / "props.in") as tmp, tmp.open("w") as f:
        f.write("# contact-law properties written by infilljoint.dem\n")
        f.write(mat("LoadingStiffness", kn))
        f.write(mat("UnloadingStiffness", cfg.K_unload))
        f.write(mat("coefficientAdhesionStiffness", 0.0))
        f.write(mat("coefficientRestitution", cfg.restitution))
        f.write(mat("coefficientRollingFriction", rmu))
        # tan_luding: k_s = P k_n; its dynamic/static friction ratio is read
        # from FluidViscosity (1: Coulomb as eq. 17) and its dashpot scale from
        # FrictionViscosity (must be > 0; the dashpot is off, tangential_damping off)
        f.write(mat("coeffFrictionStiffness", cfg.P_used))
        f.write(mat("FluidViscosity", 1.0))
        f.write(mat("FrictionViscosity", 1.0))
        # rolling_friction luding: spring ratio (eq. 18) and no rolling dashpot
        f.write(mat("coeffRollingStiffness", rolling_stiffness_ratio(cfg)))
        f.write(mat("coefficientRollingViscousDamping", 0.0))
        f.write(mat("pullOffForce", 0.0))
        f.write(mat("surfaceEnergy", 0.0))
        f.write(mat("betaeff", 0.0))
        f.write("fix m_dex all property/global overlapExponent scalar 1.0\n")
        f.write("fix m_cex all property/global adhesionExponent scalar 1.0\n")
    with atomic_output(folder / "fric0.in") as tmp, tmp.open("w") as f:
        f.write(mat("coefficientFriction", math.tan(math.radians(cfg.phi_compact_deg))))
    with atomic_output(folder / "fric.in") as tmp, tmp.open("w") as f:
        f.write(mat("coefficientFriction", math.tan(math.radians(cfg.phi_micro_deg))))
    return kn, rmu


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
