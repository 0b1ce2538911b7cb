"""`infilljoint dem tune`: micro-parameter study and automatic micro-calibration.

Small samples (the smoke size unless --particles) are run over the
micro-parameters the paper leaves open or that LIGGGHTS forces to differ,
one at a time around a base point (the first value of each); then the best
value of each parameter is combined. Every run is scored by its macro
figures' distance to the target (figures.score: squared misfits in units of
the issue's tolerances). Writes OUT/tune.json (every run, the sensitivities,
the chosen micro-parameters) and OUT/tune.md (the same as tables); an
existing tune.json or tune.md is replaced only with --force.

A tuning run shears only what the figures need: the virgin CTD (to 20 MPa,
which fixes the length scale as in the full run), CND and CNL from 5 MPa to
3.5 mm (past the CNL's peak).
Runs go to OUT/runs/<key>/ and are reused when they are finished runs of the
same settings (resumable). Any other folder there is left as it is (the run
is reported failed, naming it): the tune deletes and replaces nothing it did
not create in the same call. With --jobs N the runs go to N pool workers;
a signal (SIGHUP, SIGINT, SIGTERM) ends the workers and their LIGGGHTS."""

from __future__ import annotations

import contextlib
import json
import math
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path

from ..features import PAPER_DEM
from ..outputs import Refusal, atomic_output, check_apart, check_folder, check_new, staged, taken
from .config import Config
from .figures import macro_figures, misfits, score
from .liggghts import TERM_GRACE_S, LiggghtsError, deck_dir, own_worker, owned_processes

#: the open micro-parameters and their candidate values (the first is the base)
DEFAULT_SPACE = {
    "P_used": (0.04, 0.1, 0.25),                  # k_s/k_n: Table 1 gives 0.04
    "eta_r_used": (1.0, 0.3),                     # rolling cap: Table 1 gives 1
    "phi_compact_deg": (0.0, 10.0, 20.0, 30.0),   # friction during compaction -> density
    "radii": ((0.5e-3, 0.6e-3, 0.7e-3, 0.8e-3),   # radii and their spread (the paper gives none)
              (0.4e-3, 0.55e-3, 0.75e-3, 0.9e-3)),
    "plate_factor": (1.2, 2.0),                   # plate layer thickness / largest diameter
}
TUNE_BRANCHES = ("cnd_sigma05", "cnl_sigma05")
#: shear of the tuning paths: the full runs' CNL at 5 MPa peaks at 2.0-2.7 mm, and
#: paths to 1 mm read the friction angle 4-6 deg low (26.4-26.6 deg there)
TUNE_GAMMA_MAX_MM = 3.5
#: a one-at-a-time change enters the combination only if it lowers the score
#: by more than this (eta_r 1 -> 0.3, which leaves the response unchanged,
#: moved the smoke-size score by 0.08: sample noise)
SCORE_NOISE = 0.5


def tune_config(particles=None, **overrides) -> Config:
    """The small-sample settings of a tuning run, with micro-parameter overrides."""
    cfg = Config.smoke_config(sigma0_list=(5.0,), ctd_max=20.0, gamma_max=TUNE_GAMMA_MAX_MM,
                              cnl_stops=(), cns_K=(), rate_check_gamma=0.3, reversal_gammas=())
    if particles is not None:     # 0 or -5 is refused by Config.check, not taken as "default"
        cfg.n_particles = particles
    for k, v in overrides.items():
        if not hasattr(cfg, k):
            raise ValueError(f"unknown micro-parameter {k!r} (not a Config field)")
        setattr(cfg, k, v)
    return cfg


def _key(overrides: dict) -> str:
    if not overrides:
        return "base"
    fmt = lambda v: "-".join(f"{x:g}" for x in v) if isinstance(v, tuple) else f"{v:g}"
    return "_".join(f"{k}={fmt(v)}" for k, v in sorted(overrides.items()))


def _finished(d: Path, cfg: Config) -> bool:
    """d holds a finished run of exactly these settings."""
    try:
        return (d / "index.json").is_file() and json.loads((d / "metadata.json").read_text()).get(
            "config") == json.loads(json.dumps(asdict(cfg)))
    except (OSError, ValueError):
        return False


def _one_run(args):
    """Run (or reuse) one tuning run; returns its record. In a worker process."""
    key, overrides, particles, out = args
    from .run import run_all          # late: keeps the module importable cheaply
    d = Path(out) / "runs" / key
    cfg = tune_config(particles, **overrides)
    t0 = time.time()
    reused = _finished(d, cfg)
    if not reused:
        if taken(d):      # not this call's, and not a finished run to reuse: never deleted
            return {"key": key, "overrides": overrides,
                    "error": f"{d} exists and is not a finished run of these settings: left as it is "
                             "(remove it to run it again, or give another --out)"}
        d.mkdir(parents=True)
        with (d / "run.log").open("w") as log, contextlib.redirect_stdout(log):
            try:     # resume: --only needs it; on an empty folder it prepares the sample
                rc = run_all(cfg, d, quiet=True, resume=True, only_branches=list(TUNE_BRANCHES))
            except (LiggghtsError, Refusal) as e:   # one failed run does not stop the study
                print(f"FAILED: {e}")
                return {"key": key, "overrides": overrides,
                        "error": f"{e} (its folder {d} stays: remove it to run it again)"}
        if rc != 0:
            return {"key": key, "overrides": overrides, "error": f"run_all exit {rc}"}
    fig = macro_figures(d)
    meta = json.loads((d / "metadata.json").read_text())
    return {"key": key, "overrides": overrides, "figures": fig, "misfits": misfits(fig),
            "score": score(fig), "wall_time_s": meta.get("wall_time_s", time.time() - t0),
            "reused": reused}


def _line(rec, i, n) -> str:
    if "error" in rec:
        return f"[{i}/{n}] {rec['key']}: FAILED ({rec['error']})"
    f = rec["figures"]
    ctd = "/".join(f"{x:.1f}" for x in f["ctd_sigma_MPa"])
    return (f"[{i}/{n}] {rec['key']}: score {rec['score']:.2f} (phi {f['phi_deg']:.1f}, "
            f"phi_c {f['phi_c_deg']:.1f}, G0 {f['G_gamma0']:.2f}, N0 {f['N_gamma0']:.2f}, "
            f"CTD {ctd} MPa) {rec['wall_time_s']:.0f} s{' (reused)' if rec['reused'] else ''}")


def _end_pool(ex: ProcessPoolExecutor) -> None:
    """Ends a pool whose results are no longer awaited (a signal, an error):
    no further task starts, each worker is sent SIGTERM (it ends its LIGGGHTS
    groups, own_worker) and killed if still there after the runner's grace."""
    ex.shutdown(wait=False, cancel_futures=True)
    workers = multiprocessing.active_children()
    for w in workers:
        w.terminate()
    deadline = time.time() + TERM_GRACE_S + 5.0
    for w in workers:
        w.join(max(deadline - time.time(), 0.1))
    for w in workers:
        if w.is_alive():
            w.kill()
            w.join(1.0)
    # the pool's manager thread closes its wake-up pipe once it sees the workers gone; joined here,
    # or the interpreter's exit hook may write to that pipe as it closes (EBADF, a traceback at exit)
    ex.shutdown(wait=True)


def _run_many(todo, particles, out, jobs, records, n_total):
    args = [(k, o, particles, str(out)) for k, o in todo if k not in records]
    if jobs <= 1:
        results, ex = map(_one_run, args), None
    else:
        ex = ProcessPoolExecutor(max_workers=jobs, initializer=own_worker)
        results = ex.map(_one_run, args)
    try:
        for rec in results:
            records[rec["key"]] = rec
            print(_line(rec, len(records), n_total), flush=True)
    except BaseException:
        if ex is not None:
            _end_pool(ex)
        raise
    if ex is not None:
        ex.shutdown()


SENS_FIGURES = (("phi_deg", "diff"), ("phi_c_deg", "diff"), ("G_gamma0", "ratio"),
                ("N_gamma0", "ratio"), ("ctd_0.07", "ratio"), ("ctd_0.21", "ratio"))


def _fig_value(fig, name):
    if name.startswith("ctd_"):
        return fig["ctd_sigma_MPa"][PAPER_DEM["ctd_u_mm"].index(float(name[4:]))]
    return fig[name]


def sensitivities(records: dict, space: dict) -> list:
    """Per one-at-a-time run: how each macro figure moved from the base run
    (angles: difference in deg; stresses and slopes: ratio)."""
    base = records.get("base")
    rows = []
    if not base or "figures" not in base:
        return rows
    for p, values in space.items():
        for v in values[1:]:
            rec = records.get(_key({p: v}))
            if not rec or "figures" not in rec:
                continue
            row = {"parameter": p, "from": values[0], "to": v, "score": rec["score"]}
            for name, how in SENS_FIGURES:
                a, b = _fig_value(base["figures"], name), _fig_value(rec["figures"], name)
                row[name] = (b - a) if how == "diff" else (b / a if a else math.nan)
            rows.append(row)
    return rows


def _plan(space: dict) -> list:
    """(key, overrides) of the one-at-a-time runs: the base, then one value changed at a time."""
    base = {p: vals[0] for p, vals in space.items()}
    return [("base", base)] + [(_key({p: v}), dict(base, **{p: v}))
                               for p, vals in space.items() for v in vals[1:]]


def preflight(out: Path, space: dict, particles, jobs, target, force) -> list:
    """Every refusal of `dem tune`, before anything is written or started.

    Parameters
    ----------
    out : Path
        The output folder (absolute).
    space, particles, jobs, target, force
        As for `tune`.

    Returns
    -------
    list
        The one-at-a-time plan: (key, overrides) per run, the base first.

    Raises
    ------
    Refusal
        A bad argument, a setting no run can use, an --out in the deck or
        not writable, an existing tune.json/tune.md without force.
    """
    from .run import check_config

    if target != "paper":
        raise Refusal(f"--target: only 'paper' (the paper's DEM figures), got {target!r}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise Refusal(f"--jobs: must be an integer >= 1, got {jobs!r}")
    if particles is not None and (isinstance(particles, bool) or not isinstance(particles, int)):
        raise Refusal(f"--particles: must be an integer, got {particles!r}")
    oat = _plan(space)
    for key, overrides in oat:
        try:
            check_config(tune_config(particles, **overrides))
        except (Refusal, ValueError) as e:
            raise Refusal(f"--particles/--space ({key}): {e}") from None
    check_folder(out)
    check_apart(out, {"the deck": deck_dir()})
    check_new([out / "tune.json", out / "tune.md"], force)
    return oat


def tune(out, space=None, particles=None, jobs=1, target="paper", force=False) -> dict:
    """The micro-parameter study: one-at-a-time runs around the base, then
    the best values combined; writes OUT/tune.json and OUT/tune.md.

    Parameters
    ----------
    out : str or Path
        Output folder (runs in OUT/runs/<key>/).
    space : dict, optional
        Config field -> candidate values, the first the base (default DEFAULT_SPACE).
    particles : int, optional
        Particles per run (default: the smoke size).
    jobs : int
        Runs at the same time (pool workers).
    target : str
        Figures to fit: "paper" (the paper's DEM).
    force : bool
        Replace an existing tune.json / tune.md (run folders are never replaced).

    Returns
    -------
    dict
        What tune.json holds: every run, the sensitivities, the chosen run.

    Raises
    ------
    Refusal
        A bad argument or output, before any run (nothing written).
    LiggghtsError
        Every tuning run failed.

    Examples
    --------
    >>> tune("T", space={"P_used": (0.04, 0.1)}, jobs=2)   # doctest: +SKIP
    """
    space = dict(DEFAULT_SPACE if space is None else space)
    out = Path(out).absolute()
    oat = preflight(out, space, particles, jobs, target, force)
    records: dict = {}
    base = oat[0][1]
    n_total = len(oat) + 1
    with owned_processes():
        out.mkdir(parents=True, exist_ok=True)
        print(f"dem tune: {len(oat)} one-at-a-time runs over {', '.join(space)}, "
              f"then the combination; {jobs} at a time; in {out}", flush=True)
        _run_many(oat, particles, out, jobs, records, n_total)
        # combine, per parameter, the value whose one-at-a-time run scored best
        comb = {}
        base_score = records["base"].get("score", math.inf)
        for p, vals in space.items():
            best = min(((records.get(_key({p: v}), {}).get("score", math.inf), v) for v in vals[1:]),
                       default=(math.inf, None), key=lambda t: t[0])
            if best[0] < base_score - SCORE_NOISE:
                comb[p] = best[1]
        if len(comb) > 1:
            _run_many([(_key(comb), dict(base, **comb))], particles, out, jobs, records, n_total)
    ok = [r for r in records.values() if "score" in r]
    if not ok:
        raise LiggghtsError(f"every tuning run failed (see {out / 'runs'}/*/run.log)")
    chosen = min(ok, key=lambda r: r["score"])
    result = {"target": target, "particles": tune_config(particles).n_particles,
              "space": {k: list(v) for k, v in space.items()},
              "runs": list(records.values()), "sensitivity": sensitivities(records, space),
              "chosen": {"key": chosen["key"], "overrides": chosen["overrides"],
                         "score": chosen["score"], "figures": chosen["figures"],
                         "micro_parameters": _micro(tune_config(particles, **chosen["overrides"]))}}
    with staged():
        with atomic_output(out / "tune.json") as tmp:
            tmp.write_text(json.dumps(result, indent=1, default=list))
        with atomic_output(out / "tune.md") as tmp:
            tmp.write_text(report_md(result))
    print(f"chosen: {chosen['key']} (score {chosen['score']:.2f}); wrote {out / 'tune.json'} "
          f"and {out / 'tune.md'}", flush=True)
    return result


def _micro(cfg: Config) -> dict:
    keys = ("Y", "P_used", "phi_micro_deg", "K_unload", "beta_r", "eta_r_used", "restitution",
            "radii", "phi_compact_deg", "p_compact", "plate_factor")
    return {k: getattr(cfg, k) for k in keys}


def report_md(result: dict) -> str:
    L = [f"# DEM micro-calibration (target: {result['target']}, "
         f"{result['particles']} particles per run)", "",
         "## Runs", "", "| run | score | phi (deg) | phi_c (deg) | G_gamma0 | N_gamma0 | "
         "CTD sigma at 0.07/0.21/0.35/0.58 mm | wall (s) |", "|---|---|---|---|---|---|---|---|"]
    for r in result["runs"]:
        if "figures" not in r:
            L.append(f"| {r['key']} | failed | | | | | | |")
            continue
        f = r["figures"]
        L.append(f"| {r['key']} | {r['score']:.2f} | {f['phi_deg']:.1f} | {f['phi_c_deg']:.1f} | "
                 f"{f['G_gamma0']:.2f} | {f['N_gamma0']:.2f} | "
                 + "/".join(f"{x:.2f}" for x in f["ctd_sigma_MPa"]) + f" | {r['wall_time_s']:.0f} |")
    L += ["", "## Sensitivities (one parameter changed from the base run)", "",
          "| parameter | from -> to | d phi (deg) | d phi_c (deg) | G_gamma0 x | N_gamma0 x | "
          "CTD(0.07) x | CTD(0.21) x |", "|---|---|---|---|---|---|---|---|"]
    for s in result["sensitivity"]:
        L.append(f"| {s['parameter']} | {s['from']} -> {s['to']} | {s['phi_deg']:+.1f} | "
                 f"{s['phi_c_deg']:+.1f} | {s['G_gamma0']:.2f} | {s['N_gamma0']:.2f} | "
                 f"{s['ctd_0.07']:.2f} | {s['ctd_0.21']:.2f} |")
    c = result["chosen"]
    L += ["", f"## Chosen: {c['key']} (score {c['score']:.2f})", ""]
    L += [f"- {k} = {v}" for k, v in c["micro_parameters"].items()]
    return "\n".join(L) + "\n"
