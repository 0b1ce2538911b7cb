"""The plan of a DEM run: branches (one LIGGGHTS run each, from a restart)
of legs (one output file each), and the driver files that run them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from .config import Config, derived
from ..outputs import Refusal, write_text


def driver_vars(d):
    """LIGGGHTS `variable` lines for the driver's settings."""
    out = []
    for k, v in d.items():
        if isinstance(v, str):
            out.append(f"variable {k} string {v}")
        else:
            out.append(f"variable {k} equal {v:.12g}")
    return "\n".join(out) + "\n"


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


def build_plan(cfg: Config, dv: dict, H: float, lam: float = 1.0, only=None, gains=None):
    """Branches and legs; velocities from the target inertial number.

    Displacement targets are given in the paper's (scaled) mm and divided by
    the length scale ``lam`` to get DEM metres; ``only='virgin'`` returns the
    virgin branch alone, ``only='rest'`` everything else. ``gains``: a
    function of sigma0 (Pa) giving the servo gains {"kp", "ki"} of the CNL/CNS
    legs from it (`servo.loading_gains`); without it the legs use the gains
    the driver is given (the preparation's)."""
    pl = _Planner(cfg, dv["d_mean"], H, 1e-3 / lam, gains)
    s = cfg.cns_sigma0
    branches = [pl.virgin()]
    for s0 in cfg.sigma0_list:
        first = s0 == s  # the branches the CTD-after-shear legs start from
        branches.append(pl.shear_branch("CND", 0, s0, [cfg.cnd_ctd_gamma] if first else []))
        branches.append(pl.shear_branch("CNL", 1, s0, list(cfg.cnl_stops) if first else []))
    branches += [pl.cns_branch(s, K) for K in cfg.cns_K]
    branches += [pl.ctd_after_cnl(s, g) for g in cfg.cnl_stops if g < cfg.gamma_max]
    if cfg.cnd_ctd_gamma < cfg.gamma_max:
        branches.append(pl.ctd_after_cnd(s, cfg.cnd_ctd_gamma))
    # shear reversal from cns_sigma0: validation legs (one file per leg, gamma not monotonic)
    for kind, K in [("CND", None), ("CNL", None)] + [("CNS", K) for K in cfg.reversal_cns_K]:
        if cfg.reversal_gammas:
            branches.append(_reversal_branch(cfg, kind, K, s, pl.mm, pl.v_shear(s),
                                             pl.leg_gains(s) if kind != "CND" else {}))
    branches.append(pl.rate_check(s))
    if only == "virgin":
        branches = branches[:1]
    elif only == "rest":
        branches = branches[1:]
    return branches, {"v_comp": pl.v_comp,
                      "v_shear": {f"{x:g}": pl.v_shear(x) for x in
                                  sorted(set(list(cfg.sigma0_list) + [s]))}}


@dataclass
class _Planner:
    """The branches of `build_plan`: cfg's legs on a gouge of thickness H
    (m), d_mean the mean grain diameter (m), mm one paper millimetre in DEM
    metres, gains the servo gains of a sigma0 (Pa) or None."""
    cfg: Config
    d_mean: float
    H: float
    mm: float
    gains: object = None

    def v_shear(self, sig_MPa):
        """The shear velocity (m/s) at sigma0 from the target inertial number."""
        cfg = self.cfg
        # the loose gouge needs a slower shear at low stress to stay quasi-static
        low = cfg.inertial_number_low > 0 and sig_MPa <= cfg.low_stress_MPa
        I = cfg.inertial_number_low if low else cfg.inertial_number
        gdot = I / (self.d_mean * math.sqrt(cfg.density / (sig_MPa * 1e6)))
        return gdot * self.H

    @property
    def v_comp(self):
        """The CTD legs' velocity (m/s)."""
        return self.cfg.ctd_rate_factor * self.v_shear(1.0)

    def leg_gains(self, s_MPa):
        if self.gains is None:
            return {}
        g = self.gains(s_MPa * 1e6)
        return {"kp": g["kp"], "ki": g["ki"]}

    def virgin(self) -> Branch:
        """The virgin CTD: loading with a restart at each sigma0, then unloading."""
        cfg, v_comp = self.cfg, self.v_comp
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
        return virgin

    def shear_branch(self, kind, servo, s, stops):
        """A CND or CNL shear from sigma0 = s to gamma_max, pausing (and
        saving a restart) at each stop below it."""
        cfg = self.cfg
        st = sig_tag(s)
        tag = f"{kind.lower()}_{st}"
        b = Branch(tag, f"s_{st}.restart", after="virgin")
        g_list = [g for g in stops if g < cfg.gamma_max] + [cfg.gamma_max]
        for k, g in enumerate(g_list):
            b.legs.append(Leg(tag, kind,
                              dict(servo=servo, k_cns=0.0, sig0=s * 1e6,
                                   v_shear=self.v_shear(s), gam_stop=g * self.mm,
                                   **(self.leg_gains(s) if servo else {})),
                              restart_out=(f"{tag}_g{g:g}.restart"
                                           if g != cfg.gamma_max else None),
                              part=k))
        return b

    def cns_branch(self, s, K) -> Branch:
        """A CNS shear of stiffness K (MPa/mm) from sigma0 = s to gamma_max."""
        st = sig_tag(s)
        b = Branch(f"cns_{st}_K{K:g}", f"s_{st}.restart", after="virgin")
        b.legs.append(Leg(f"cns_{st}_K{K:g}", "CNS",
                          dict(servo=1, k_cns=K * 1e6 / self.mm, sig0=s * 1e6,
                               v_shear=self.v_shear(s), gam_stop=self.cfg.gamma_max * self.mm, K_MPa_mm=K,
                               **self.leg_gains(s))))
        return b

    def ctd_after_cnl(self, s, g) -> Branch:
        """CTD unloading then reloading after the CNL shear at sigma0 = s stopped at gamma g."""
        cfg, st = self.cfg, sig_tag(s)
        b = Branch(f"ctd_after_cnl_{st}_gamma{g:g}", f"cnl_{st}_g{g:g}.restart",
                   after=f"cnl_{st}")
        stem = f"ctd_after_cnl_{st}_gamma{g:g}"
        b.legs.append(Leg(stem + "_unload", "CTD",
                          dict(dir=-1, sig_stop=cfg.ctd_after_unload_frac * s * 1e6,
                               v_comp=self.v_comp)))
        b.legs.append(Leg(stem + "_reload", "CTD",
                          dict(dir=1, sig_stop=cfg.ctd_after_load_to * 1e6,
                               v_comp=self.v_comp)))
        return b

    def ctd_after_cnd(self, s, g) -> Branch:
        """CND shear (to gamma g, from sigma0 = s) then loading CTD then unloading CTD."""
        cfg, st = self.cfg, sig_tag(s)
        stem = f"ctd_after_cnd_{st}_gamma{g:g}"
        b = Branch(stem, f"cnd_{st}_g{g:g}.restart", after=f"cnd_{st}")
        # the CND has raised sigma already: load by a factor (negative target)
        b.legs.append(Leg(stem + "_load", "CTD",
                          dict(dir=1, sig_stop=-cfg.ctd_after_cnd_load_factor,
                               v_comp=self.v_comp)))
        b.legs.append(Leg(stem + "_unload", "CTD",
                          dict(dir=-1, sig_stop=cfg.ctd_after_unload_frac * s * 1e6,
                               v_comp=self.v_comp)))
        return b

    def rate_check(self, s) -> Branch:
        """Rate check: the same CNL at half the shear rate."""
        st = sig_tag(s)
        b = Branch(f"ratecheck_cnl_{st}_half", f"s_{st}.restart", after="virgin")
        b.legs.append(Leg(f"ratecheck_cnl_{st}_halfrate", "CNL",
                          dict(servo=1, k_cns=0.0, sig0=s * 1e6,
                               v_shear=0.5 * self.v_shear(s),
                               gam_stop=self.cfg.rate_check_gamma * self.mm, **self.leg_gains(s))))
        return b


def _reversal_branch(cfg, kind, K, s, mm, v, gains):
    """A shear from sigma0 = s through cfg.reversal_gammas (mm), back and forth:
    one leg name (one CSV), one part per stretch, each with its direction
    (shear_dir: the deck's leg ends when gamma passes gam_stop that way).
    CNS: each part's servo line starts from its own start state, which is the
    previous part's end (the line continues, up to the servo's error there)."""
    st = sig_tag(s)
    tag = f"reversal_{kind.lower()}_{st}" + (f"_K{K:g}" if kind == "CNS" else "")
    b = Branch(tag, f"s_{st}.restart", after="virgin")
    before = 0.0
    for k, g in enumerate(cfg.reversal_gammas):
        d = 1 if g > before else -1
        b.legs.append(Leg(tag, kind, dict(servo=int(kind != "CND"), k_cns=(K or 0.0) * 1e6 / mm,
                                          sig0=s * 1e6, v_shear=d * v, gam_stop=g * mm, shear_dir=d,
                                          **({"K_MPa_mm": K} if kind == "CNS" else {}), **gains),
                          part=k))
        before = g
    return b


def branch_driver_text(cfg, branch: Branch, common: dict, servo_gains) -> str:
    """The LIGGGHTS driver of one branch (its variables, then the deck files)."""
    # the filtered servo's digest goes to the legs that include its file only: a branch
    # without servo legs (virgin CTD, CND) keeps its driver and --resume reuses it
    filter_digest = common.get("servo_filter_digest")
    head = {k: v for k, v in common.items() if k != "servo_filter_digest"}
    lines = [driver_vars(dict(head, restart_in=branch.restart_in)),
             "include ${dem_dir}/branch.in\n", damping_text(cfg)]
    if "_g" in branch.restart_in:
        # the state was saved in the middle of a shear: rest first (plate held)
        lines.append("velocity ctrl set 0 0 0 units box\n"
                     "fix hold_top top move linear 0 0 0 units box\n"
                     f"run {cfg.rest_steps}\nunfix hold_top\n")
    last_part = {}
    for leg in branch.legs:
        last_part[leg.name] = leg.part
    for leg in branch.legs:
        p = dict(leg.params)
        v = {"leg": f"{leg.name}:{leg.part}", "raw_file": raw_name(leg),
             "nout": cfg.nout, "chunk": cfg.chunk}
        if leg.kind == "CTD":
            v.update(v_comp=p["v_comp"], dir=p["dir"], sig_stop=p["sig_stop"])
            lines.append(driver_vars(v) + "include ${dem_dir}/leg_ctd.in\n")
        else:
            v.update(v_shear=p["v_shear"], gam_stop=p["gam_stop"], shear_dir=p.get("shear_dir", 1),
                     servo=p["servo"], sig0=p["sig0"], k_cns=p["k_cns"],
                     kp=p.get("kp", servo_gains["kp"]), ki=p.get("ki", servo_gains["ki"]),
                     rest_file=rest_name(leg), rest_load=int(bool(cfg.rest_load_held)),
                     rest_steps=(cfg.rest_steps if leg.part == last_part[leg.name]
                                 else 0))
            if p["servo"] and cfg.servo_load_filter > 0:
                # the low-pass filtered servo (dem/servo_filter.in); a CND leg keeps leg_shear.in
                v.update(servo_filter=cfg.servo_load_filter,
                         **({"servo_filter_digest": filter_digest} if filter_digest else {}))
                lines.append(driver_vars(v) + "include ${dem_dir}/servo_filter.in\nunfix servo_lp\n")
            else:
                lines.append(driver_vars(v) + "include ${dem_dir}/leg_shear.in\n")
        if leg.restart_out:
            lines.append(f"write_restart {leg.restart_out}\n")
    return "".join(lines)


def damping_text(cfg) -> str:
    """The driver lines of the non-viscous damping (dem/damping.in), '' without
    it (`damping_nonviscous` = 0: the driver is the one of the deck before it)."""
    if cfg.damping_nonviscous == 0:
        return ""
    return (driver_vars({"damp_D": cfg.damping_nonviscous,
                         "damp_affine": int(cfg.damping_frame == "affine"),
                         "t_plate": derived(cfg)["t_plate"]})
            + "include ${dem_dir}/damping.in\n")


def raw_name(leg: Leg) -> str:
    return f"raw_{leg.name}_{leg.part}.txt"


def rest_name(leg: Leg) -> str:
    """The samples of the rest after a shear leg (rows as in raw_name's file)."""
    return f"rest_{leg.name}_{leg.part}.txt"


def write_branch_driver(cfg, branch: Branch, work: Path, common: dict,
                        servo_gains):
    """Writes the branch's driver and removes the raw files it will rewrite."""
    for leg in branch.legs:
        (work / raw_name(leg)).unlink(missing_ok=True)
        (work / rest_name(leg)).unlink(missing_ok=True)
    path = work / f"br_{branch.name}.in"
    write_text(path, branch_driver_text(cfg, branch, common, servo_gains))
    return path


def branch_finished(cfg, branch: Branch, work: Path, common: dict, servo_gains) -> bool:
    """True if an earlier run in `work` ran this very branch to its end: the
    same driver text (every setting and velocity), an end marker for every
    leg on its screen, every raw file and restart it writes present."""
    drv, scr = work / f"br_{branch.name}.in", work / f"br_{branch.name}.screen"
    if not (drv.is_file() and scr.is_file()):
        return False
    if _without_deck_path(drv.read_text()) != _without_deck_path(
            branch_driver_text(cfg, branch, common, servo_gains)):
        return False
    screen = scr.read_text(errors="replace")
    return all(f"LEGEND {leg.name}:{leg.part}" in screen and (work / raw_name(leg)).is_file()
               and (not leg.restart_out or (work / leg.restart_out).is_file())
               for leg in branch.legs)


def _without_deck_path(text: str) -> str:
    """A driver without the deck's location (its contents are in deck_digest)."""
    return "".join(line for line in text.splitlines(keepends=True)
                   if not line.startswith("variable dem_dir "))


def branches_held(branches, index) -> list | None:
    """The names of the loading branches (not the virgin CTD) whose legs the
    folder's index lists, or None if it holds every branch of the plan: the
    `only` a replay of the folder needs."""
    files = {e["file"] for e in index}
    have = [b.name for b in branches[1:] if any(f"{leg.name}.csv" in files for leg in b.legs)]
    return None if len(have) == len(branches) - 1 else have


def with_prerequisites(branches, names):
    """The named branches and the ones they start from, in plan order."""
    by = {b.name: b for b in branches}
    keep, todo = set(), list(names)
    while todo:
        n = todo.pop()
        if n not in by:
            raise Refusal(f"--only: {n}: unknown branch (branches: {', '.join(sorted(by))})")
        keep.add(n)
        if by[n].after in by:
            todo.append(by[n].after)
    return [b for b in branches if b.name in keep]
