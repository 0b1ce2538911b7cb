"""The DEM workflows: a full run (prepare, virgin CTD, branches, collect),
re-collection of an earlier run, and the installation check. Every argument
and every output file is checked (`preflight`) before LIGGGHTS starts."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from ..outputs import Refusal, check_apart, check_folder, is_number, require_input, staged, taken, write_text
from .collect import collect, read_leg
from .config import LEGACY, SAMPLE_FIELDS, SETTINGS_FILE, Config, derived, settings_text, stiffness_matrices
from .liggghts import (INSTALL_HINT, LiggghtsError, deck_dir, deck_digest, find_liggghts, liggghts_version,
                       owned_processes, run_jobs, run_liggghts, wait)
from .plan import branch_finished, branches_held, build_plan, driver_vars, with_prerequisites, write_branch_driver
from .report import length_scale, quasi_static_report, summary
from .sample import generate_sample, parse_state, prepare_figures, write_props
from .servo import loading_gains, preparation_gains

SAMPLE_RECORD = "sample.json"     # in OUT/work: the settings the prepared sample was made with
SAMPLE_RESTARTS = ("released.restart", "virgin.restart")


def _run_branches(req: _RunRequest, branches, common, gains, jobs, times, rerun: set):
    """Runs the branches; with `resume`, a branch an earlier run finished with
    the same driver is kept (its outputs are reused, its wall time from its files)
    unless the branch it starts from runs again (`rerun`: the names of the
    branches run, updated; its restart is then new)."""
    cfg, work = req.cfg, req.work
    jl = []
    for b in branches:
        if req.reuses(b.name) and b.after not in rerun and branch_finished(cfg, b, work, common, gains):
            drv, scr = work / f"br_{b.name}.in", work / f"br_{b.name}.screen"
            times[b.name] = max(scr.stat().st_mtime - drv.stat().st_mtime, 0.0)
            print(f"[{b.name}] reusing the finished branch of the earlier run", flush=True)
            continue
        rerun.add(b.name)
        jl.append((b.name, write_branch_driver(cfg, b, work, common, gains), b.after))
    run_jobs(req.exe, jl, work, req.np_procs, jobs, req.quiet, times)


def _plan_outputs(cfg: Config):
    """Branches of cfg's plan (names do not depend on the sample) and the CSV files it writes."""
    branches = build_plan(cfg, derived(cfg), 1.0, 1.0)[0]
    return branches, sorted({leg.name + ".csv" for b in branches for leg in b.legs})


def _stored_settings(work: Path, out: Path, whole_run: bool):
    """(where, settings, whole) of the earlier run: the config in OUT/metadata.json
    if whole_run and there is one (whole True: every setting is recorded), else the
    sample's (work/sample.json, else the metadata's; whole False: the sample's
    settings are what to check); None if there is no record."""
    meta, sample = out / "metadata.json", work / SAMPLE_RECORD
    records = [(meta, "config", True)] if whole_run and meta.is_file() else [(sample, None, False), (meta, "config", False)]
    for f, key, whole in records:
        if f.is_file():
            try:
                d = json.loads(f.read_text())
            except ValueError:
                raise Refusal(f"{f}: not valid JSON: cannot check the stored sample's settings") from None
            d = d.get(key, {}) if key else d
            return f, {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}, whole
    return None


def _prepared_with(work: Path):
    """The MPI process count the sample in work/ was prepared with (None: not recorded)."""
    try:
        return json.loads((work / SAMPLE_RECORD).read_text()).get("mpi_processes")
    except (OSError, ValueError):
        return None


def check_config(cfg: Config) -> None:
    """Config.check, and every number of the settings finite (a NaN from
    --set would otherwise reach LIGGGHTS and fail there, after the preparation).

    Parameters
    ----------
    cfg : Config

    Raises
    ------
    Refusal
        Naming the field and its value.

    Examples
    --------
    >>> check_config(Config.smoke_config(gamma_max=float("nan")))   # doctest: +SKIP
    Refusal: gamma_max (--set): must be a finite number, got nan
    """
    for k, v in asdict(cfg).items():
        vals = v if isinstance(v, (tuple, list)) else (v,)
        for x in vals:
            if isinstance(x, float) and not is_number(x):
                raise Refusal(f"{k} (--set): must be a finite number, got {v!r}")
    cfg.check()


def _write_json(path: Path, obj) -> None:
    write_text(path, json.dumps(obj, indent=1))


def preflight(cfg: Config, out: Path, np_procs: int, jobs: int, resume: bool, only, force: bool):
    """Every refusal of `dem run`, before anything is written or started."""
    if jobs < 1:
        raise Refusal(f"--jobs: must be >= 1, got {jobs}")
    if np_procs < 1:
        raise Refusal(f"--np: must be >= 1, got {np_procs}")
    check_config(cfg)
    branches, csvs = _plan_outputs(cfg)
    if only:
        if not resume:
            raise Refusal("--only: needs --resume (the other legs are collected from OUT/work of an earlier run)")
        with_prerequisites(branches[1:], only)
    check_folder(out)
    check_apart(out, {"the deck": deck_dir()})
    work = out / "work"
    if resume:
        stored = _stored_settings(work, out, bool(only))
        if stored is None:
            if any((work / r).exists() for r in SAMPLE_RESTARTS):
                raise Refusal(f"{work}: --resume: no {SAMPLE_RECORD} or metadata.json records the settings of "
                              "the prepared sample, so they cannot be checked (run without --resume)")
            return
        where, old, whole = stored
        new = asdict(cfg)
        # a field the record lacks was added after that run, which ran as the deck before it
        # (config.LEGACY; a damped --only branch must not join legs run before the damping existed)
        default = dict(asdict(Config.smoke_config() if cfg.smoke else Config()), **LEGACY)
        # a partial re-run mixes with the legs of an earlier finished run: every setting must match; with
        # only the sample recorded (a run stopped before its outputs), the legs it collects are those whose
        # branch finished with this run's very driver (branch_finished), so the sample's settings suffice
        keys = list(new) if whole else SAMPLE_FIELDS
        for k in keys:
            was = old.get(k, default[k])
            if was != new[k]:
                why = "" if k in old else " (not recorded: the value before the field existed)"
                raise Refusal(f"{where}: {k}: the stored run used {was!r}{why}, "
                              f"this one asks for {new[k]!r}; --resume {'--only ' if only else ''}needs the same settings")
        return
    if force:
        return
    there = [out / f for f in ["index.json", "metadata.json", SETTINGS_FILE] + csvs if taken(out / f)]
    if work.is_dir() and any(work.iterdir()):
        there.append(work)
    if there:
        raise Refusal(f"{there[0]}: --out: exists and would be replaced; `dem run` does not replace what it "
                      "did not create (--resume continues that run, --force replaces)")


@dataclass(frozen=True)
class _RunRequest:
    """What `dem run` was asked for, checked (`preflight`), with the LIGGGHTS
    it runs on: the arguments of `run_all` that every phase of the run reads."""
    cfg: Config
    out: Path
    exe: str
    version: str
    deck: Path
    np_procs: int = 1
    jobs: int = 1
    keep_work: bool = False
    quiet: bool = False
    resume: bool = False
    only_branches: tuple | list | None = None

    @property
    def work(self) -> Path:
        return self.out / "work"

    def reuses(self, branch: str) -> bool:
        """Whether a branch an earlier run finished (with the same driver) is kept:
        with --resume, every branch but the ones --only names (those run again)."""
        return self.resume and branch not in (self.only_branches or ())


@dataclass
class _Sample:
    """The prepared sample: the generated packing (`smp`), the state after the
    plates (`st`), gouge thickness H (m), plate area S (m^2), the released
    cell's solid fraction (None: not reported), and how it was prepared."""
    smp: dict
    st: dict
    H: float
    S: float
    phi_s: float | None
    t_prep: float
    reused: bool


@dataclass
class _Paths:
    """The loading paths run: every branch of the plan, their wall times (s),
    the length scale and the servo gains of the shear legs."""
    branches: list
    times: dict
    lam: float
    lam_info: dict
    leg_gains: dict
    pv: dict


def run_all(cfg: Config, out: Path, *, np_procs=1, jobs=1, keep_work=False,  # noqa: PLR0913  (dem run's options)
            quiet=False, resume=False, only_branches=None, force=False):
    out = Path(out).absolute()
    preflight(cfg, out, np_procs, jobs, resume, only_branches, force)
    exe = find_liggghts()
    if not exe:
        print(INSTALL_HINT, file=sys.stderr)
        return 2
    deck = deck_dir()
    req = _RunRequest(cfg, out, exe, liggghts_version(exe), deck, np_procs, jobs, keep_work, quiet, resume,
                      only_branches)
    with owned_processes():
        return _run(req)


def _run(req: _RunRequest) -> int:
    """The run's phases in order: sample, virgin CTD and the other paths, outputs."""
    cfg, work = req.cfg, req.work
    work.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    dv = derived(cfg)
    print(f"infilljoint dem: LIGGGHTS {req.version} ({req.exe}); {cfg.n_particles} particles, "
          f"seed {cfg.seed}, dt {dv['dt']:.3g} s; output {req.out}", flush=True)
    smp = _write_sample(req)
    common = {"props_file": "props.in", "fric_file": "fric.in",
              "dem_dir": str(req.deck), "deck_digest": deck_digest(req.deck), "dt": dv["dt"], "skin": dv["skin"],
              "thermo_every": cfg.thermo_every}
    # servo gains of the preparation from the stiffness of the plate/gouge
    # contact layer; the shear legs' gains follow from the virgin CTD (servo.py)
    gains = preparation_gains(cfg, dv)
    sample = _prepare(req, dv, common, gains, smp)
    paths = _run_paths(req, dv, common, gains, sample)
    index, qs, wall = _write_outputs(req, dv, gains, sample, paths, t_start)
    print(f"wrote {len(index)} CSV files, index.json, metadata.json and {SETTINGS_FILE} to {req.out} "
          f"in {wall:.0f} s", flush=True)
    summary(qs)
    if not req.keep_work:
        _remove_branch_restarts(work, paths.branches, t_start)
    return 0


def _write_sample(req: _RunRequest) -> dict:
    """The sample's packing and contact properties in OUT/work (on --resume,
    props.in keeps its file time: the earlier preparation's wall time is read from it)."""
    work = req.work
    t_files = (work / "props.in").stat().st_mtime if (req.resume and (work / "props.in").exists()) else None
    smp = generate_sample(req.cfg, work / "sample.data")
    write_props(req.cfg, work)
    if t_files is not None:
        os.utime(work / "props.in", (t_files, t_files))
    return smp


def _prepare(req: _RunRequest, dv: dict, common: dict, gains: dict, smp: dict) -> _Sample:
    """Phase 1: the sample's preparation (compaction, friction, release, plates),
    or its reuse on --resume; `common` gains the virgin state's plate position
    and the digests of the optional deck files."""
    cfg, work = req.cfg, req.work
    prep, plates = _write_preparation_drivers(cfg, work, dv, common, gains, smp)
    print("phase 1/3: sample preparation (compaction, friction, release, plates)",
          flush=True)
    t_prep = 0.0
    reused = False
    for drv, label in ((prep, "prepare"), (plates, "plates")):
        if label == "prepare" and req.resume and (work / "released.restart").exists():
            print("[prepare] reusing released.restart", flush=True)
            reused = True
            scr = work / "prepare_driver.screen"
            if scr.exists() and (work / "props.in").exists():
                # wall time of the earlier run, from file times
                t_prep += scr.stat().st_mtime - (work / "props.in").stat().st_mtime
            continue
        if label == "plates" and req.resume and (work / "virgin.restart").exists() \
                and (work / "plates_driver.screen").exists() \
                and "STATE " in (work / "plates_driver.screen").read_text(errors="replace"):
            print("[plates] reusing virgin.restart", flush=True)
            with contextlib.suppress(OSError):
                t_prep += ((work / "plates_driver.screen").stat().st_mtime
                           - (work / "prepare_driver.screen").stat().st_mtime)
            continue
        if label == "prepare":  # a new sample: record what it is made with (checked by --resume;
            # the process count is not checked: it changes the sample, not what may load it)
            _write_json(work / SAMPLE_RECORD, dict(cfg.sample_settings(), mpi_processes=req.np_procs))
        t_prep += wait(run_liggghts(req.exe, drv, work, req.np_procs, label, quiet=req.quiet))
    # the gouge's density for its impedance: the solid fraction of the released
    # cell (checked here, before the long legs, when the loading gains need it)
    phi_s = prepare_figures(work).get("release_relaxed", {}).get("solid_fraction")
    if phi_s is None and cfg.servo_load_kpz > 0:
        raise Refusal(f"servo_load_kpz = {cfg.servo_load_kpz:g}: {work / 'prepare_driver.screen'} has no "
                      "solid fraction of the released cell (PROGRESS release_relaxed), which the gouge's "
                      "impedance needs: re-prepare the sample (without --resume) or set servo_load_kpz=0")
    st = parse_state(work / "plates_driver.screen")
    # gouge thickness: distance of the plate centroids minus one plate
    # thickness (each centroid lies about t_plate/2 behind its inner face)
    H = st["yc"] - st["ycbot"] - dv["t_plate"]
    S = st["lx"] * st["lz"]
    common.update(xc0=st["xc"], yc0=st["yc"])
    if cfg.damping_nonviscous > 0:  # the branch drivers include dem/damping.in
        common.update(damping_digest=deck_digest(req.deck, ("damping.in",)))
    if cfg.servo_load_filter > 0:  # the servo legs' drivers include dem/servo_filter.in
        common.update(servo_filter_digest=deck_digest(req.deck, ("servo_filter.in",)))
    return _Sample(smp, st, H, S, phi_s, t_prep, reused)


def _write_preparation_drivers(cfg: Config, work: Path, dv: dict, common: dict, gains: dict, smp: dict):
    """The LIGGGHTS drivers of the preparation (dem/prepare.in) and of the plates (dem/plates.in)."""
    prep = work / "prepare_driver.in"
    write_text(prep, driver_vars(dict(common, data_file="sample.data", fric0_file="fric0.in",
                               p_compact=cfg.p_compact, p_release=cfg.p_release,
                               erate=cfg.erate, erate_fast=cfg.erate_fast,
                               phi_fast=cfg.phi_fast, erate_rel=cfg.erate_rel,
                               p_fast=cfg.p_fast_factor * cfg.p_compact,
                               relax_steps=cfg.relax_steps, chunk=cfg.chunk,
                               sum_r3=smp["sum_r3"], released_file="released.restart"))
                    + "include ${dem_dir}/prepare.in\n")
    plates = work / "plates_driver.in"
    write_text(plates, driver_vars(dict(common, released_file="released.restart",
                                 p_release=cfg.p_release, relax_steps=cfg.relax_steps,
                                 t_plate=dv["t_plate"], y_margin=cfg.y_margin,
                                 d_ctrl=0.2 * min(cfg.radii), sum_r3=smp["sum_r3"],
                                 kp=gains["kp"], ki=gains["ki"], settle_steps=cfg.settle_steps,
                                 restart_file="virgin.restart"))
                      + "include ${dem_dir}/plates.in\n")
    return prep, plates


def _run_paths(req: _RunRequest, dv: dict, common: dict, gains: dict, sample: _Sample) -> _Paths:
    """Phases 2 and 3: the virgin CTD, which fixes the length scale (see
    docs/dem.md) and the shear legs' gains, then the other branches."""
    cfg, work, H = req.cfg, req.work, sample.H
    virgin, pv = build_plan(cfg, dv, H, 1.0, only="virgin")
    print(f"phase 2/3: virgin CTD (gouge thickness {H * 1e3:.2f} mm, "
          f"plate {sample.S * 1e6:.1f} mm^2)", flush=True)
    times, rerun = {}, set()
    _run_branches(req, virgin, common, gains, 1, times, rerun)
    got = read_leg(work, [leg for leg in virgin[0].legs if leg.name == "ctd_virgin_load"])
    if got is None:
        raise LiggghtsError(f"virgin CTD: no raw output in {work}")
    A = got[0]
    lam, lam_info = length_scale(cfg, A)
    print(f"length scale: DEM x {lam:.4g} = paper mm convention "
          f"({lam_info['rule']})", flush=True)
    leg_gains = {}

    def gains_at(sig0):
        if sig0 not in leg_gains:
            leg_gains[sig0] = loading_gains(cfg, dv, H, sample.phi_s, A[:, 1], A[:, 3], sig0)
        return leg_gains[sig0]

    rest, pv = build_plan(cfg, dv, H, lam, only="rest", gains=gains_at)
    all_rest = rest
    if req.only_branches:
        rest = with_prerequisites(rest, req.only_branches)
    print(f"phase 3/3: {len(rest)} branches of loading paths, {req.jobs} at a time",
          flush=True)
    _run_branches(req, rest, common, gains, req.jobs, times, rerun)
    if req.only_branches:
        # a partial run collects the other legs from work/ only where their branch ran to its end
        # with this very driver: a branch stopped midway left a raw file that is not a leg
        all_rest = [b for b in all_rest if b in rest or branch_finished(cfg, b, work, common, gains)]
    return _Paths(virgin + all_rest, times, lam, lam_info, leg_gains, pv)


def _write_outputs(req: _RunRequest, dv: dict, gains: dict, sample: _Sample, paths: _Paths, t_start: float):
    """The CSV files, index.json, metadata.json and settings.toml, together or
    not at all; returns (index, the quasi-static report, the wall time in s)."""
    cfg, work, out = req.cfg, req.work, req.out
    with staged():   # the CSV files, index.json and metadata.json appear together or not at all
        index, series = collect(paths.branches, work, out, paths.lam)
        qs = quasi_static_report(cfg, dv, sample.H, series, work)
        wall = time.time() - t_start
        if req.only_branches and (out / "metadata.json").exists():
            # partial re-run: keep the wall times of the branches not re-run
            old = json.loads((out / "metadata.json").read_text())
            paths = replace(paths, times=dict(old.get("wall_time_branches_s", {}), **paths.times))
            wall = sum(paths.times.values()) + sample.t_prep
            partial = {"rerun_branches": sorted(set(req.only_branches)),
                       "previous_wall_time_s": old.get("wall_time_s")}
        else:
            partial = None
        meta = _metadata(req, dv, gains, sample, paths, wall, qs)
        if partial:
            meta["partial_rerun"] = partial
        _write_json(out / "metadata.json", meta)
        _write_json(out / "index.json", index)
        write_settings(out, cfg, req.np_procs, req.jobs, branches_held(paths.branches, index))
    return index, qs, wall


def _metadata(req: _RunRequest, dv: dict, gains: dict, sample: _Sample, paths: _Paths, wall: float, qs: dict) -> dict:
    """metadata.json of a run: how it ran, its settings, the sample and the quasi-static checks."""
    cfg, st = req.cfg, sample.st
    kn, rmu = stiffness_matrices(cfg)
    return {
        "generator": "infilljoint.dem (python -m infilljoint.dem run)",
        "liggghts_version": req.version, "liggghts_executable": req.exe,
        "mpi_processes": req.np_procs, "parallel_branches": req.jobs,
        # a sample prepared under MPI is another sample: how this one was made
        "preparation": {"reused": sample.reused, "mpi_processes": _prepared_with(req.work)},
        "host": platform.node(), "python": platform.python_version(),
        "wall_time_s": wall, "wall_time_prepare_s": sample.t_prep,
        "wall_time_branches_s": paths.times,
        "config": asdict(cfg),
        "length_scale": dict(paths.lam_info, factor=paths.lam),
        "derived": dict(dv, kn_matrix_N_per_m=kn.tolist(),
                        rolling_coefficient_matrix=rmu.tolist(),
                        servo=dict(gains, shear_legs={f"{s / 1e6:g}": g for s, g in sorted(paths.leg_gains.items())}),
                        velocities_m_per_s=paths.pv),
        "sample": dict(sample.smp, virgin_state=st, gouge_thickness_m=sample.H,
                       plate_area_m2=sample.S,
                       n_gouge=int(st["ngouge"]), n_plate_top=int(st["ntop"]),
                       n_plate_bottom=int(st["nbot"]),
                       periodic_cell=prepare_figures(req.work)),
        "units": {"csv": "mm and MPa (the deck runs in SI, physical size: "
                         "no length scaling)",
                  "signs": "sigma>0 compression, u>0 closure, tau>0 and gamma>0 "
                           "in the shear direction (paper eq. 20)"},
        "quasi_static": qs,
    }


def _remove_branch_restarts(work: Path, branches: list, t_start: float) -> None:
    """The branch restarts this run wrote go; the sample restarts stay (for --resume)."""
    for b in branches:
        for leg in b.legs:
            p = work / leg.restart_out if leg.restart_out else None
            if p and p.name not in SAMPLE_RESTARTS and p.exists() and p.stat().st_mtime >= t_start - 1:
                p.unlink()


def write_settings(out: Path, cfg: Config, np_procs: int, jobs: int, only,
                   made_by: str = "written by infilljoint dem run", note: str = "") -> Path:
    """OUT/settings.toml: the settings the folder was made with, which
    `dem run --config` replays (`only`: the branches, if not the whole plan;
    `made_by`, `note`: comment lines on top)."""
    replay = f"infilljoint dem run --config {out.name}/{SETTINGS_FILE} --out DIR" + (" --resume" if only else "")
    f = out / SETTINGS_FILE
    write_text(f, settings_text(cfg, {"np": np_procs, "jobs": jobs, "only": only},
                               f"the settings {out.name} was made with ({made_by})\n"
                               f"replay: {replay}\n" + (f"{note}\n" if note else "")
                               + "[run]: dem run's options, [config]: infilljoint.dem.config.Config (SI)"))
    return f


def recollect(out: Path, force: bool = False):
    """Rebuild the CSV files, index.json and the checks of metadata.json from
    OUT/work. Replaces the files the earlier run listed in its index.json; any
    other existing file of the plan only with force."""
    out = require_input(Path(out).absolute(), "--out", folder=True)
    mf = out / "metadata.json"
    if not mf.is_file():
        raise Refusal(f"{mf}: --out: no metadata.json, so not the output folder of `infilljoint dem run`")
    try:
        meta = json.loads(mf.read_text())
        H = float(meta["sample"]["gouge_thickness_m"])
        lam = float(meta["length_scale"]["factor"])
        cfg = Config.from_dict(meta["config"], str(mf))
    except ValueError as e:
        raise Refusal(f"{mf}: not valid JSON or a bad value ({e})") from None
    except (KeyError, TypeError) as e:
        raise Refusal(f"{mf}: {e}: missing (needed to re-collect: config, sample.gouge_thickness_m, "
                      "length_scale.factor)") from None
    work = require_input(out / "work", "--out/work", folder=True)
    dv = derived(cfg)
    virgin, _ = build_plan(cfg, dv, H, 1.0, only="virgin")
    rest, _ = build_plan(cfg, dv, H, lam, only="rest")
    branches = virgin + rest
    listed = set()
    if (out / "index.json").is_file():
        try:
            listed = {e["file"] for e in json.loads((out / "index.json").read_text())}
        except (ValueError, TypeError, KeyError):
            listed = set()
    if not force:
        for name in sorted({leg.name + ".csv" for b in branches for leg in b.legs} - listed):
            if taken(out / name):
                raise Refusal(f"{out / name}: --out: exists and is not listed in index.json; not replaced "
                              "(--force replaces it)")
    with staged():   # nothing replaced unless everything is
        index, series = collect(branches, work, out, lam)
        if not index:
            raise Refusal(f"{work}: no raw output (raw_*.txt) of any leg to collect")
        meta["quasi_static"] = quasi_static_report(cfg, dv, H, series, work)
        meta["sample"]["periodic_cell"] = prepare_figures(work)
        meta["sample"].pop("solid_fraction_after_release", None)
        _write_json(mf, meta)
        _write_json(out / "index.json", index)
    print(f"re-collected {len(index)} CSV files in {out}")
    summary(meta["quasi_static"])
    return 0


def check():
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
    with tempfile.TemporaryDirectory() as tmp:
        td = Path(tmp)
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
                           cwd=td, capture_output=True, text=True, check=False)
        txt = (td / "s.txt").read_text(errors="replace") if (td / "s.txt").exists() else ""
        if r.returncode != 0 or "ERROR" in txt:
            m = re.search(r"^ERROR.*$", txt, re.M)
            print("contact law test FAILED: " + (m.group(0) if m else r.stderr[-500:]),
                  file=sys.stderr)
            return 1
    print("contact law test: ok (edinburgh/stiffness + history + epsd2)")
    return 0
