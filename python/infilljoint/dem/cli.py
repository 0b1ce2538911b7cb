"""`infilljoint dem run|check|tune|collect`: the command line of the DEM deck."""

from __future__ import annotations

import functools
import sys
from pathlib import Path

from ..outputs import Parser, Refusal, require_input
from ..signals import Stopped, stop_on_signals
from .config import Config, read_settings
from .figures import macro_figures, score, table
from .liggghts import LiggghtsError
from .run import check, recollect, run_all


def _space(items) -> dict | None:
    """--space FIELD=V1;V2;... items -> {field: (values...)}, typed as the Config field."""
    if not items:
        return None
    space = {}
    for item in items:
        key, _, vals = item.partition("=")
        typed = []
        for v in vals.split(";"):
            c = Config()
            try:
                c.set_field(f"{key}={v}")
            except Refusal as e:
                raise Refusal(f"--space {item}: {str(e).split(': ', 1)[1]}") from None
            typed.append(getattr(c, key))
        space[key] = tuple(typed)
    return space


def _stoppable(main):
    """SIGHUP, SIGINT and SIGTERM end the command cleanly: every process it
    started is ended, no output half-written, one line, exit code 128 + N."""
    @functools.wraps(main)
    def run(argv=None) -> int:
        argv = list(sys.argv[1:] if argv is None else argv)
        try:
            with stop_on_signals():
                return main(argv)
        except Stopped as e:
            print(f"infilljoint dem {argv[0] if argv else ''}: stopped by {e.name}; the LIGGGHTS runs it "
                  "started are ended, no output half-written", file=sys.stderr)
            return e.code
    return run


def _parser() -> Parser:
    """`infilljoint dem`'s parser: one sub-command per _add_* below."""
    ap = Parser(prog="infilljoint dem", description="LIGGGHTS companion deck of the joint model")
    sub = ap.add_subparsers(dest="cmd", required=True)
    for add in (_add_run, _add_check, _add_tune, _add_ensemble, _add_collect):
        add(sub)
    return ap


def _add_run(sub) -> None:
    r = sub.add_parser("run", help="prepare the sample and run all loading paths")
    r.add_argument("--out", default="dem_out", help="output folder (CSV, JSON)")
    r.add_argument("--np", type=int, default=None, help="MPI processes per LIGGGHTS run (>= 1; default "
                                                        "1 or the --config file's)")
    r.add_argument("--jobs", type=int, default=None,
                   help="independent branches run at the same time (>= 1; default 1 or the --config file's)")
    r.add_argument("--smoke", action="store_true", help="small, short version (CI)")
    r.add_argument("--config", default=None, metavar="FILE",
                   help="the settings of FILE (a folder's settings.toml or metadata.json) instead of the "
                        "defaults (the committed deck's); --seed, --particles, --set, --np, --jobs, --only "
                        "override it")
    r.add_argument("--seed", type=int, default=None)
    r.add_argument("--particles", type=int, default=None)
    r.add_argument("--keep-work", action="store_true", help="keep restart files")
    r.add_argument("--quiet", action="store_true")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a Config field (expert use; recorded in metadata)")
    r.add_argument("--only", default=None, metavar="BRANCH[,BRANCH]",
                   help="with --resume: re-run these branches (and the unfinished ones they "
                        "start from); the finished legs are collected from OUT/work")
    r.add_argument("--resume", action="store_true",
                   help="continue the run in --out: reuse its prepared sample (refused if the "
                        "sample settings differ) and replace its outputs")
    r.add_argument("--force", action="store_true",
                   help="replace the outputs of an earlier run in --out (files the run did not write stay)")


def _add_check(sub) -> None:
    k = sub.add_parser("check", help="without DIR: check that LIGGGHTS and the deck are "
                                     "usable; with DIR: the macro figures of each data "
                                     "folder beside the paper's DEM")
    k.add_argument("dirs", nargs="*", metavar="DIR")
    k.add_argument("--against", default=None, metavar="DIR2",
                   help="also each leg of DIR2 against the same leg of DIR (the validation "
                        "measure: between two seeds, the DEM's own scatter), and DIR's "
                        "rate-check noise in the same measure")


def _add_tune(sub) -> None:
    t = sub.add_parser("tune", help="micro-parameter study and micro-calibration on small "
                                    "samples (writes OUT/tune.json and OUT/tune.md)")
    t.add_argument("--target", default="paper", help="figures to fit (paper: the paper's DEM)")
    t.add_argument("--out", default="dem_tune")
    t.add_argument("--jobs", type=int, default=1, help="tuning runs at the same time")
    t.add_argument("--particles", type=int, default=None, help="per run (default: smoke size)")
    t.add_argument("--space", action="append", default=[], metavar="FIELD=V1;V2;...",
                   help="candidate values of a micro-parameter, the first is the base "
                        "(repeatable; replaces the default space; tuples with commas)")
    t.add_argument("--force", action="store_true",
                   help="replace tune.json and tune.md of an earlier tune in --out (run folders are never replaced)")


def _add_ensemble(sub) -> None:
    e = sub.add_parser("ensemble", help="one deck, several seeds on Dask (a LocalCluster or --scheduler): "
                                         "each seed's dem run and the seed mean and spread of every leg")
    e.add_argument("--seeds", required=True, metavar="A-B[,C]", help="seeds, e.g. 1-8 or 1,3,5 (at least 2)")
    e.add_argument("--out", required=True, help="the ensemble folder (seed folders, mean CSVs, index, settings)")
    e.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786); default a LocalCluster on this machine")
    e.add_argument("--np", type=int, default=1, help="MPI processes per LIGGGHTS run of a seed")
    e.add_argument("--jobs", type=int, default=1, help="branches at a time within a seed")
    e.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers, seeds at a time (default cores // (np x jobs))")
    e.add_argument("--config", default=None, metavar="FILE", help="settings file (default: the ensemble's own, "
                                                                  "else the committed deck's)")
    e.add_argument("--smoke", action="store_true", help="the smoke deck (CI)")
    e.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")


def _add_collect(sub) -> None:
    c = sub.add_parser("collect", help="rebuild CSV/JSON from OUT/work of a run")
    c.add_argument("--out", default="dem_out")
    c.add_argument("--force", action="store_true", help="also replace plan files not in the old index.json")


@_stoppable
def main(argv=None) -> int:
    """Exit code 0 done, 1 LIGGGHTS failed, 2 refused (one line naming the
    option or file and the rule) or LIGGGHTS missing, 128 + N stopped by
    signal N (SIGHUP, SIGINT, SIGTERM)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    a = _parser().parse_args(argv)
    commands = {"check": _cmd_check, "tune": _cmd_tune, "collect": _cmd_collect, "ensemble": _cmd_ensemble,
                "run": _cmd_run}
    try:
        return commands[a.cmd](a)
    except (Refusal, ValueError, OSError) as e:   # OSError: a missing file, a read-only --out, a full disk
        print(f"infilljoint dem {a.cmd}: refused: {e}", file=sys.stderr)
        return 2
    except LiggghtsError as e:
        print(f"infilljoint dem {a.cmd}: error: {e}", file=sys.stderr)
        return 1


def _cmd_check(a) -> int:
    if not a.dirs:
        return check()
    for d in a.dirs + ([a.against] if a.against else []):
        require_input(d, "--against" if d == a.against else "DIR", folder=True)
    for d in a.dirs:
        fig = macro_figures(d)
        print(table(fig, f"{d} (score {score(fig):.2f})"))
        if a.against:
            from . import scatter
            print(scatter.table(scatter.leg_differences(d, a.against), d, a.against))
    return 0


def _cmd_tune(a) -> int:
    from .tune import tune
    tune(Path(a.out), space=_space(a.space), particles=a.particles, jobs=a.jobs,
         target=a.target, force=a.force)
    return 0


def _cmd_collect(a) -> int:
    return recollect(Path(a.out), force=a.force)


def _cmd_ensemble(a) -> int:
    from .ensemble import ensemble
    return ensemble(a.seeds, a.out, scheduler=a.scheduler, np_procs=a.np, jobs=a.jobs,
                    workers=a.workers, config=a.config, smoke=a.smoke, sets=a.set)


def _cmd_run(a) -> int:
    if a.config and a.smoke:
        raise Refusal("--config, --smoke: one or the other (the file holds every setting)")
    cfg, recorded = read_settings(a.config) if a.config else (
        Config.smoke_config() if a.smoke else Config(), {})
    if a.seed is not None:
        cfg.seed = a.seed
    if a.particles is not None:
        cfg.n_particles = a.particles
    for item in a.set:
        cfg.set_field(item)
    return run_all(cfg, Path(a.out), np_procs=recorded.get("np", 1) if a.np is None else a.np,
                   jobs=recorded.get("jobs", 1) if a.jobs is None else a.jobs,
                   keep_work=a.keep_work, quiet=a.quiet, resume=a.resume,
                   only_branches=a.only.split(",") if a.only else recorded.get("only"), force=a.force)
