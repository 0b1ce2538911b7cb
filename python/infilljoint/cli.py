"""Command line: `infilljoint paper|run|dem|calibrate|validate ...`."""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib


def _parameters(overrides: dict):
    from . import _core

    return _core.Parameters(**{k: float(v) for k, v in overrides.items()})


def _leg(spec: dict):
    from .paths import CND, CNL, CNS, CTD, Mixed

    spec = dict(spec)
    kind = str(spec.pop("kind", "")).upper()
    makers = {"CTD": CTD, "CND": CND, "CNL": CNL, "CNS": CNS, "MIXED": Mixed}
    if kind not in makers:
        raise ValueError(f"leg kind must be one of {', '.join(makers)}, got {kind!r}")
    try:
        return makers[kind](**spec)
    except TypeError as e:
        raise ValueError(f"{kind} leg: {e}") from None


def cmd_paper(args) -> int:
    from .paper import run_paper

    dem_dir = Path(args.dem) if args.dem else Path("data/dem")
    summary = run_paper(args.out, tol=args.tol, points=args.points,
                        dem_dir=dem_dir if dem_dir.exists() else None, plots=not args.no_plots)
    for name, s in summary["paths"].items():
        print(f"  {name:28s} {s['kind']}  sigma0 {s['sigma0']:6.2f}  end: tau {s['tau_end']:7.3f}  "
              f"sigma {s['sigma_end']:7.3f}  u {s['u_end']:8.4f}")
    print(f"CSV files written to {Path(args.out).resolve()}")
    for f in summary["figures"]:
        print(f"figure: {Path(f).resolve()}")
    return 0


def cmd_run(args) -> int:
    from . import _core
    from .paths import drive

    spec = tomllib.loads(Path(args.file).read_text())
    p = _parameters(spec.get("parameters", {}))
    start = spec.get("start", {})
    joint = _core.Joint(p, **{k: float(v) for k, v in start.items()})
    run = spec.get("run", {})
    legs = [_leg(l) for l in spec.get("legs", [])]
    if not legs:
        raise ValueError(f"{args.file}: no [[legs]]")
    points = int(run.get("points", 200))
    r = drive(p, legs, start=joint, tol=float(run.get("tol", 1e-8)), points=points)
    out = Path(args.out or run.get("out") or Path(args.file).with_suffix(".csv"))
    r.to_csv(out)
    print(f"{len(legs)} legs, {len(r)} rows -> {out}")
    print(f"final state: tau {r.tau[-1]:.6g}  sigma {r.sigma[-1]:.6g}  u {r.u[-1]:.6g}  gamma {r.gamma[-1]:.6g}")
    return 0


def _delegate(module: str, func: str, argv) -> int:
    try:
        mod = importlib.import_module(f"infilljoint.{module}")
    except ModuleNotFoundError as e:
        print(f"infilljoint: this installation has no {module} module ({e})", file=sys.stderr)
        return 2
    return int(getattr(mod, func)(list(argv)) or 0)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="infilljoint", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    pp = sub.add_parser("paper", help="the relation along the paper's paths: CSV and PNG")
    pp.add_argument("--out", default="out/paper")
    pp.add_argument("--tol", type=float, default=1e-8)
    pp.add_argument("--points", type=int, default=200)
    pp.add_argument("--dem", default=None, help="DEM data folder to overlay (default data/dem if present)")
    pp.add_argument("--no-plots", action="store_true")
    pr = sub.add_parser("run", help="run a path described in a TOML file")
    pr.add_argument("file")
    pr.add_argument("--out", default=None)
    for name in ("dem", "calibrate", "validate"):
        sub.add_parser(name, help=f"{name} (see infilljoint {name} --help)", add_help=False)
    if argv and argv[0] in ("dem", "calibrate", "validate"):
        target = {"dem": ("dem", "main"), "calibrate": ("calibration", "main_calibrate"),
                  "validate": ("validation", "main_validate")}[argv[0]]
        return _delegate(*target, argv[1:])
    args = ap.parse_args(argv)
    try:
        return {"paper": cmd_paper, "run": cmd_run}[args.command](args)
    except (ValueError, OSError, tomllib.TOMLDecodeError) as e:
        print(f"infilljoint {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
