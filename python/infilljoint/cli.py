"""Command line: `infilljoint paper|run|dem|calibrate|validate|import|predict ...`.

Exit codes: 0 done, 1 ran but did not converge, 2 refused (a bad argument or
input file, one line naming it, the field and the rule; nothing written),
128 + N stopped by signal N (SIGHUP, SIGINT, SIGTERM: one line, nothing
half-written). Every argument and input is checked and every output file
claimed (no existing file replaced without --force, no output on an input)
before the long work starts; a command's outputs appear together at its end."""
from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

from .outputs import Parser, Refusal, check_apart, check_folder, check_new, require_input, staged, write_text
from .signals import Stopped, stop_on_signals


def _names(s: str | None):
    return [x.strip() for x in s.split(",") if x.strip()] if s else None


def _sigmas(opt: str, s: str | None):
    try:
        return [float(x) for x in s.split(",")] if s else None
    except ValueError:
        raise Refusal(f"{opt}: must be comma-separated numbers (MPa), got {s!r}") from None


def cmd_paper(args) -> int:
    """The paper's results on the built-in defaults: the relation (Table 2)
    along the paper's paths, then, when DEM data is present, calibration on
    its CND/CTD/CNL legs and validation on its other CNL and CNS legs."""
    from . import validation
    from .paper import output_files, run_paper
    from .paths import MAX_POINTS

    out = Path(args.out)
    dem = Path(args.dem)
    if args.points > MAX_POINTS:
        raise Refusal(f"--points: at most {MAX_POINTS} rows per leg, got {args.points}")
    use_dem = not args.no_dem and (dem / "index.json").exists()
    check_apart(out, {"--dem": dem if use_dem else None})
    val_out = out / "validation"
    check_new(output_files(out, not args.no_plots)
              + (validation.output_files(val_out, not args.no_plots) if use_dem else []), args.force)
    with staged():   # the whole set or nothing (an error, Ctrl-C)
        print("[1/2] the relation with Table 2 along the paper's paths")
        summary = run_paper(out, tol=args.tol, points=args.points, plots=not args.no_plots)
        if use_dem:
            print(f"[2/2] calibration on {dem} and validation (about a minute)...", flush=True)
            v = validation.run_validation(dem, val_out, figures=not args.no_plots)
    for name, s in summary["paths"].items():
        print(f"  {name:28s} {s['kind']}  sigma0 {s['sigma0']:6.2f}  end: tau {s['tau_end']:7.3f}  "
              f"sigma {s['sigma_end']:7.3f}  u {s['u_end']:8.4f}")
    print(f"CSV files written to {out.resolve()}")
    for f in summary["figures"]:
        print(f"figure: {Path(f).resolve()}")
    if not use_dem:
        print(f"[2/2] skipped: no DEM data in {dem} (infilljoint dem run --out {dem} makes it)")
        return 0
    print(v["report"])
    print(f"worst normalised RMS over the validation paths: {v['validation_paper_worst']:.3f} "
          f"(Coulomb-slip joint {v['validation_coulomb_worst']:.3f}) "
          f"(goal {validation.GOAL_RMS})")
    print(f"validation written to {val_out.resolve()} (validation.md, calibration.json, figures)")
    for f in v["figures"]:
        print(f"figure: {Path(f).resolve()}")
    return 0


def cmd_run(args) -> int:
    """Drives the path of a TOML run file and writes it as CSV."""
    from . import _core
    from .paths import drive
    from .runfile import load_runfile

    src = require_input(args.file, "run file", folder=False)
    spec = load_runfile(src, _core.Parameters.names)
    try:
        p = _core.Parameters(**spec.parameters)
        joint = _core.Joint(p, **spec.start)
    except ValueError as e:
        raise Refusal(f"{src}: [parameters]/[start]: {e}") from None
    out = Path(args.out) if args.out else spec.out or src.with_suffix(".csv")
    check_apart(out, {"the run file": src}, "--out / [run] out")
    check_new([out], args.force)
    r = drive(p, spec.legs, start=joint, tol=spec.tol, points=spec.points)
    r.to_csv(out)
    print(f"{len(spec.legs)} legs, {len(r)} rows -> {out}")
    print(f"final state: tau {r.tau[-1]:.6g}  sigma {r.sigma[-1]:.6g}  u {r.u[-1]:.6g}  gamma {r.gamma[-1]:.6g}")
    return 0


def _calibration_data(a):
    """The Dataset `calibrate` fits: every leg of the inputs (folders and
    files), CNS and shear unload-reload legs included, unless
    --cnl-calibration names the CNL levels to use; each leg left out is
    named in the dataset's notes with the reason."""
    from .dataset import Dataset
    from .validation import split

    ds = Dataset.from_inputs(a.inputs)
    if a.cnl_calibration in (None, "all"):
        return ds
    cal, left = split(ds.legs, _sigmas("--cnl-calibration", a.cnl_calibration))
    out = ds.subset(cal["cnd"] + cal["ctd"] + cal["cnl"] + [p for p in left if p.kind == "CNS"])
    out.notes += [f"{p.name}: not used: held out by --cnl-calibration (sigma0 not listed)"
                  for p in left if p.kind == "CNL"]
    return out


def _not_inputs(outputs, legs, given) -> None:
    """No output may be an input (a given file or folder, a leg's file or its
    index.json) or lie inside an input folder, --force or not."""
    read = [str(g) for g in given] + [p.name for p in legs] + [str(Path(p.name).parent / "index.json") for p in legs]
    check_apart({"output": [str(f) for f in outputs]}, {"the input": read})


def cmd_calibrate(a) -> int:
    """Fits the relation to every leg given (CND, CTD, CNL, CNS with its K,
    shear unload-reload legs; folders with index.json, e.g. from
    `infilljoint import`, or CSV files with the kind in their names), each
    leg weighted by its index.json "weight"; prints the fitted parameters
    with their uncertainties beside Table 2, what is not determined and
    which test would determine it; writes OUT/calibration.json, the fit
    figures (OUT/fit_<kind>.png) and, if asked, the 3DEC commands
    (--export-3dec) and a JSON of the SI properties (--export-json).
    Exit 1 if the optimizer did not converge."""
    from . import export, figures
    from .calibration import calibrate
    from .prediction import replays
    from .spread import SPREAD_FLOOR

    out = Path(a.out)
    check_apart({"--out": out, "--export-3dec": a.export_3dec, "--export-json": a.export_json},
                {"the input": a.inputs})   # before any input is read
    ds = _calibration_data(a)
    files = [out / "calibration.json"]
    if not a.no_figures:
        files += figures.figure_files(out, "fit", {p.kind for p in ds.legs})
    exports = [(Path(f), fn) for f, fn in ((a.export_3dec, export.to_3dec), (a.export_json, export.to_json)) if f]
    if a.export_tolerance is not None and not 0.0 < a.export_tolerance < 1.0:
        raise Refusal(f"--export-tolerance: must be in (0, 1), got {a.export_tolerance}")
    _not_inputs(files + [f for f, _ in exports], ds.legs, a.inputs)
    check_new(files + [f for f, _ in exports], a.force)
    n = ds.counts()
    print("calibration legs: " + ", ".join(f"{v} {k}" for k, v in n.items()))
    for p in ds.legs:
        if p.weight != 1.0:
            print(f"  {Path(p.name).name}: weight {p.weight:g}")
    spread = [p for p in ds.legs if p.spread is not None]
    if spread:
        print(f"  {len(spread)} of {len(ds.legs)} legs are seed means: their rows weighted by the seed spread "
              f"(1/max(std, {SPREAD_FLOOR:g} x the leg's RMS std), RMS 1 per leg and quantity)")
    for line in ds.notes:
        print(f"  {line}")
    fit = calibrate(data=ds, free=_names(a.free), hold=a.hold, fix_constants=not a.free_constants,
                    extended=a.extended, tol=a.tol, max_points=a.max_points)
    print(fit.report())
    with staged():   # calibration.json, its figures and exports appear together or not at all
        write_text(files[0], json.dumps(fit.to_dict(), indent=2))
        written = [files[0]]
        if not a.no_figures:
            shown = [p.subsample(300) for p in ds.legs]
            preds = {k: (v if isinstance(v, dict) else None) for k, v in replays(fit.parameters, shown, a.tol).items()}
            written += figures.draw_legs(shown, {"fitted relation": preds}, fit.parameters, out, "fit", "calibration")
        tol = a.export_tolerance if a.export_tolerance is not None else export.DEFAULT_TOLERANCE
        for f, fn in exports:
            write_text(f, fn(fit.parameters, tol, source=str(files[0])))
            written.append(f)
    print("\nwritten: " + ", ".join(str(f) for f in written))
    return 0 if fit.success else 1


def _user_data(folder: Path) -> bool:
    """folder holds files that are not an earlier `validate --synthetic` output
    (an index.json whose "source" says synthetic): data --force may not replace."""
    if not folder.is_dir() or not any(folder.iterdir()):
        return False
    try:
        source = json.loads((folder / "index.json").read_text()).get("source", "")
    except (OSError, ValueError, AttributeError):
        return True
    return not str(source).startswith("synthetic")


def cmd_validate(a) -> int:
    """Calibrates, predicts the validation legs, writes figures and tables.
    Says first which legs it holds out (CNL at sigma0 other than the lowest
    and highest, unless --cnl-calibration; every CNS leg; the CNL and CNS
    shear reversal legs, reversal_*, whose reversal figures it prints too;
    with --extended the extended relation also fits a CND reversal, as its
    stretches). With --synthetic
    the data folder is first written from the relation itself: into
    DATA_DIR if given (a new or empty folder), else OUT/synthetic_data.
    Exit 1 if an optimizer did not converge."""
    from . import validation
    from .synthetic import synthetic_dataset

    out = Path(a.out)
    data = Path(a.data_dir or (out / "synthetic_data" if a.synthetic else "data/dem"))
    check_apart({"--out": out, "--synthetic DATA_DIR": data if a.synthetic else None},
                {"DATA_DIR": None if a.synthetic and not _user_data(data) else data, "--spread-with": a.spread_with})
    if a.spread_with:
        require_input(a.spread_with, "--spread-with", folder=True)
    cc = _sigmas("--cnl-calibration", a.cnl_calibration)
    check_new(validation.output_files(out, not a.no_figures), a.force)
    if a.synthetic:
        check_folder(data, "DATA_DIR")
        # user data was refused by check_apart above; --force replaces an earlier synthetic folder
        if data.is_dir() and any(data.iterdir()) and not a.force:
            raise Refusal(f"{data}: DATA_DIR: --synthetic writes a new data folder, this one has files "
                          "(give a new folder, or --force to write over an earlier synthetic one)")
        synthetic_dataset(data)
    else:
        require_input(data, "DATA_DIR", folder=True)
    s = validation.run_validation(data, out, cnl_calibration=cc, extended=a.extended, free=_names(a.free),
                                  hold=a.hold, fix_constants=not a.free_constants, tol=a.tol,
                                  max_points=a.max_points, figures=not a.no_figures, log=print,
                                  spread_with=a.spread_with)
    print(s.get("report_extended") or s["report"])
    print()
    print("validation, normalised RMS per leg and quantity (no fitting):")
    print("\n".join(validation.comparison_text(s, markdown_table=False)))
    if s.get("reversal"):
        print("\nshear reversal figures, the data beside each model (no fitting):")
        print("\n".join(validation.reversal_text(s, markdown_table=False)))
    print(f"written: {out / 'validation.md'}, validation.json, calibration.json, {len(s['figures'])} figures")
    return 0 if s["converged"] else 1


def _pairs(values, upper: bool = False) -> dict:
    """NAME=VALUE items (comma separated, the option repeatable) as a dict;
    a bare VALUE is stored under "" (every file)."""
    out = {}
    for v in values or ():
        for item in v.split(","):
            if not item.strip():
                continue
            k, eq, val = item.partition("=")
            k, val = (k.strip(), val.strip()) if eq else ("", k.strip())
            out[k] = val.upper() if upper else val
    return out


def cmd_import(a) -> int:
    """Reads lab exports (description lines, a header with units, comma,
    semicolon or tab), tells each leg's kind from its data and writes OUT:
    one CSV per leg in the layout gamma_mm,u_mm,tau_MPa,sigma_MPa (u > 0
    closure) and index.json, which calibrate, validate and predict read.
    A file that cannot be read as stated is refused and nothing is written."""
    from .data import KINDS
    from .labimport import QUANTITIES, LENGTH_UNITS, STRESS_UNITS, ImportOptions, import_files

    files = [require_input(f, "input", folder=False) for f in a.files]
    cols = _pairs(a.columns)
    units = {k: v.lower() for k, v in _pairs(a.units).items()}
    for k in cols:
        if k not in QUANTITIES:
            raise Refusal(f"--columns: {k!r} is not one of {', '.join(QUANTITIES)} (give QUANTITY=COLUMN)")
    for k, v in units.items():
        if k not in QUANTITIES + ("stress", "length"):
            raise Refusal(f"--units: {k!r} is not one of {', '.join(QUANTITIES)}, stress, length")
        table = STRESS_UNITS if k in ("tau", "sigma", "stress") else LENGTH_UNITS
        if v not in table:
            raise Refusal(f"--units {k}={v}: not one of {', '.join(table)}")
    kinds = _pairs(a.kind, upper=True)
    for k, v in kinds.items():
        if v not in KINDS:
            raise Refusal(f"--kind {k + '=' if k else ''}{v}: not one of {', '.join(KINDS)}")
    stiff = {}
    for k, v in _pairs(a.stiffness).items():
        try:
            stiff[k] = float(v)
        except ValueError:
            raise Refusal(f"--stiffness {v!r}: must be a number (MPa/mm)") from None
        if not stiff[k] >= 0 or stiff[k] == float("inf"):
            raise Refusal(f"--stiffness {v!r}: must be a finite K >= 0 (MPa/mm)")
    opts = ImportOptions(columns=cols, units=units, dilation_positive=a.dilation_positive, kind=kinds,
                         stiffness=stiff)
    legs = import_files(files, Path(a.out), opts, force=a.force)
    for leg in legs:
        n = len(leg.data["gamma"])
        print(f"{leg.source.name} -> {Path(a.out) / (leg.name + '.csv')}: {leg.kind}, {n} rows ({leg.why})")
    print(f"written: {Path(a.out) / 'index.json'} ({len(legs)} legs)")
    return 0


def cmd_predict(a) -> int:
    """Replays given parameters (a calibration.json) over measured legs (a
    folder or CSV files), no refit: writes each predicted path
    (OUT/<leg>_predicted.csv), prediction.json (normalised RMS per leg and
    quantity) and the figures; prints the RMS table."""
    from .dataset import Dataset
    from .prediction import load_parameters, output_files, predict_legs

    p = load_parameters(require_input(a.parameters, "--parameters", folder=False))
    ds = Dataset.from_inputs(a.inputs)
    _not_inputs(output_files(a.out, ds.legs, not a.no_figures), ds.legs, a.inputs)
    check_new(output_files(a.out, ds.legs, not a.no_figures), a.force)
    with staged():   # the replayed legs, figures and prediction.json appear together or not at all
        r = predict_legs(p, ds.legs, Path(a.out), tol=a.tol, figures=not a.no_figures)
    print(f"{'leg':40s} kind  normalised RMS (relation - data)/range")
    for name, e in r["legs"].items():
        rms = ", ".join(f"{q} {v:.4f}" for q, v in e.get("rms", {}).items()) or f"not replayed: {e['error']}"
        print(f"{Path(name).name:40s} {e['kind']:4s}  {rms}")
    print(f"written: {Path(a.out) / 'prediction.json'}, {len(r['legs'])} CSV, {len(r['figures'])} figures")
    return 0 if all("rms" in e for e in r["legs"].values()) else 1


def _parser():
    ap = Parser(prog="infilljoint", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    for add in (_add_paper, _add_run, _add_calibrate, _add_validate, _add_import, _add_predict):
        add(sub).add_argument("--force", action="store_true", help="replace existing output files")
    sub.add_parser("dem", help="the LIGGGHTS deck (see infilljoint dem --help)", add_help=False)
    return ap


# the --hold option of calibrate and validate
_HOLD_HELP = "NAME (held at its start value) or NAME=VALUE (MPa, mm, deg), comma separated, repeatable"


def _add_paper(sub):
    pp = sub.add_parser("paper", help="the relation along the paper's paths: CSV and PNG")
    pp.add_argument("--out", default="out/paper")
    pp.add_argument("--tol", type=float, default=1e-8)
    pp.add_argument("--points", type=int, default=200)
    pp.add_argument("--dem", default="data/dem", help="DEM data folder for calibration and validation")
    pp.add_argument("--no-dem", action="store_true", help="the relation's paths only")
    pp.add_argument("--no-plots", action="store_true")
    return pp


def _add_run(sub):
    pr = sub.add_parser("run", help="run a path described in a TOML file", description=cmd_run.__doc__)
    pr.add_argument("file")
    pr.add_argument("--out", default=None, help="CSV file (default: [run] out, else FILE with .csv)")
    return pr


def _add_calibrate(sub):
    from .calibration import CONSTANTS, DEFAULT_FREE

    pc = sub.add_parser("calibrate", help="fit the relation to every leg given", description=cmd_calibrate.__doc__)
    pc.add_argument("inputs", nargs="+", help="data folder(s) and/or CSV files")
    pc.add_argument("--free", default=None, help="comma-separated parameters to fit (default: "
                    + ",".join(DEFAULT_FREE) + ")")
    pc.add_argument("--hold", action="append", default=None, help=_HOLD_HELP)
    pc.add_argument("--free-constants", action="store_true",
                    help="also fit " + ", ".join(CONSTANTS) + " (held at 3.5, 2.7, 20, 1/3 by default)")
    pc.add_argument("--extended", action="store_true", help="also fit the extensions beyond the paper (docs/theory.md)")
    pc.add_argument("--cnl-calibration", default=None,
                    help="sigma0 values (MPa, comma separated) of the CNL shears to fit; the others are held out "
                         "for `infilljoint validate` (default: every leg given)")
    pc.add_argument("--tol", type=float, default=1e-6)
    pc.add_argument("--max-points", type=int, default=60)
    pc.add_argument("--out", default=".", help="folder for calibration.json and the figures (default: current folder)")
    pc.add_argument("--no-figures", action="store_true")
    pc.add_argument("--export-3dec", default=None, metavar="FILE",
                    help="also write the 3DEC commands (block contact jmodel assign / property, SI)")
    pc.add_argument("--export-json", default=None, metavar="FILE", help="also write the SI properties as JSON")
    pc.add_argument("--export-tolerance", type=float, default=None,
                    help="the plugin's tolerance property in the exports (default 1e-8)")
    return pc


def _add_validate(sub):
    pv = sub.add_parser("validate", help="calibrate, then predict the validation legs", description=cmd_validate.__doc__)
    pv.add_argument("data_dir", nargs="?", default=None,
                    help="data folder (default: data/dem; with --synthetic: OUT/synthetic_data)")
    pv.add_argument("--out", default="out/validation")
    pv.add_argument("--cnl-calibration", default=None,
                    help="sigma0 values (comma separated) of the CNL shears used for calibration "
                         "(default: lowest and highest); the others are validation paths")
    pv.add_argument("--extended", action="store_true",
                    help="also fit and validate the extended relation (beside the paper's and the Coulomb-slip joint)")
    pv.add_argument("--free", default=None, help="comma-separated parameters to fit (default: Table 2 without sigma_ref)")
    pv.add_argument("--hold", action="append", default=None, help=_HOLD_HELP)
    pv.add_argument("--free-constants", action="store_true", help="also fit 3.5, 2.7, 20 and 1/3")
    pv.add_argument("--tol", type=float, default=1e-6)
    pv.add_argument("--max-points", type=int, default=60)
    pv.add_argument("--no-figures", action="store_true")
    pv.add_argument("--synthetic", action="store_true",
                    help="first write a synthetic data folder (the relation plus noise) and validate on it")
    pv.add_argument("--spread-with", default=None, metavar="DIR2",
                    help="another seed's folder of the same deck: each validation leg's seed spread (DIR2's leg "
                         "against DATA_DIR's, as dem check --against) beside the errors, and the band between the "
                         "two in the figures (an ensemble folder carries its spread itself)")
    return pv


def _add_import(sub):
    pi = sub.add_parser("import", help="lab exports -> contract-layout legs + index.json", description=cmd_import.__doc__)
    pi.add_argument("files", nargs="+", help="lab files (CSV/TXT: description lines, a header, rows)")
    pi.add_argument("--out", required=True, help="folder for the legs and index.json")
    pi.add_argument("--columns", action="append", default=None,
                    help="QUANTITY=COLUMN (gamma, u, tau, sigma; a header name or a 1-based number), comma separated")
    pi.add_argument("--units", action="append", default=None,
                    help="QUANTITY=UNIT or stress=UNIT / length=UNIT (Pa, kPa, MPa, GPa; m, cm, mm, um)")
    pi.add_argument("--dilation-positive", action="store_true",
                    help="the files' normal displacement grows with dilation (flipped: u > 0 is closure here)")
    pi.add_argument("--kind", action="append", default=None,
                    help="KIND (every file) or FILE=KIND: CTD, CND, CNL, CNS (default: told from the data)")
    pi.add_argument("--stiffness", action="append", default=None,
                    help="K (MPa/mm) of the CNS legs, or FILE=K (default: fitted to sigma against u)")
    return pi


def _add_predict(sub):
    pq = sub.add_parser("predict", help="replay given parameters over measured legs (no refit)",
                        description=cmd_predict.__doc__)
    pq.add_argument("inputs", nargs="+", help="data folder(s) and/or CSV files")
    pq.add_argument("--parameters", required=True, help="calibration.json (or a JSON object of parameters)")
    pq.add_argument("--out", required=True, help="folder for the predicted paths, prediction.json and figures")
    pq.add_argument("--tol", type=float, default=1e-6)
    pq.add_argument("--no-figures", action="store_true")
    return pq


def _check_numbers(a) -> None:
    for opt in ("tol", "points", "max_points"):
        v = getattr(a, opt, None)
        if v is not None and not v > 0:
            raise Refusal(f"--{opt.replace('_', '-')}: must be > 0, got {v}")


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "dem":  # its own parser; no compiled core needed
        return int(importlib.import_module("infilljoint.dem").main(argv[1:]) or 0)
    args = _parser().parse_args(argv)
    cmd = {"paper": cmd_paper, "run": cmd_run, "calibrate": cmd_calibrate, "validate": cmd_validate,
           "import": cmd_import, "predict": cmd_predict}[args.command]
    try:
        with stop_on_signals():
            _check_numbers(args)
            return cmd(args)
    except Stopped as e:  # the outputs' temporaries are gone: nothing half-written
        print(f"infilljoint {args.command}: stopped by {e.name}; no file half-written", file=sys.stderr)
        return e.code
    except (ValueError, OSError) as e:  # Refusal is a ValueError: bad argument or input
        print(f"infilljoint {args.command}: refused: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # the integrator could not meet its tolerance
        print(f"infilljoint {args.command}: did not converge: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
