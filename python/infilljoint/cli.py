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
    """The paper's results on the built-in defaults: the relation (Table 2)
    along the paper's paths, then, when DEM data is present, calibration on
    its CND/CTD/CNL legs and validation on its other CNL and CNS legs."""
    from .paper import run_paper

    out = Path(args.out)
    print("[1/2] the relation with Table 2 along the paper's paths")
    summary = run_paper(out, tol=args.tol, points=args.points, plots=not args.no_plots)
    for name, s in summary["paths"].items():
        print(f"  {name:28s} {s['kind']}  sigma0 {s['sigma0']:6.2f}  end: tau {s['tau_end']:7.3f}  "
              f"sigma {s['sigma_end']:7.3f}  u {s['u_end']:8.4f}")
    print(f"CSV files written to {out.resolve()}")
    for f in summary["figures"]:
        print(f"figure: {Path(f).resolve()}")
    dem = Path(args.dem)
    if args.no_dem or not (dem / "index.json").exists():
        print(f"[2/2] skipped: no DEM data in {dem} (infilljoint dem run --out {dem} makes it)")
        return 0
    from .validation import run_validation

    val_out = out / "validation"
    print(f"[2/2] calibration on {dem} and validation (about a minute)...", flush=True)
    v = run_validation(dem, val_out, figures=not args.no_plots)
    print(v["report"])
    print(f"worst normalised RMS over the validation paths: {v['validation_worst']:.3f} (goal 0.10)")
    print(f"validation written to {val_out.resolve()} (validation.md, calibration.json, figures)")
    for f in v["figures"]:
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
    pp.add_argument("--dem", default="data/dem", help="DEM data folder for calibration and validation")
    pp.add_argument("--no-dem", action="store_true", help="the relation's paths only")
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
