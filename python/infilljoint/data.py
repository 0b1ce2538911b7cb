"""Measured paths: one leg per file in the contract layout, its kind, and
the data folders (index.json or file names) they come in."""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .kinds import linear_stiffness
from .outputs import Refusal, is_number
from .paths import HEADER, read_path, read_std

KINDS = ("CTD", "CND", "CNL", "CNS")
MIN_POINTS = 3
MONOTONIC_JITTER = 1e-3     # tolerated step back of the control variable, x its span
MAX_SIGMA_MPA = 200.0       # no direct-shear test on a gouge carries 200 MPa: a file above it is in kPa or Pa
CHECK_PREFIXES = ("ratecheck",)
#: legs whose gamma goes back (shear reversal, `dem run`'s reversal_* files): read with their
#: stretches (load_path(..., reversal=True)); validate --extended fits a CND one (PathData.stretches) for the
#: extended relation, never the others
REVERSAL_PREFIX = "reversal"


@dataclass
class SeedSpread:
    """The scatter of the DEM samples about one leg, row by row.

    Parameters
    ----------
    std : dict or None
        Quantity (gamma, u, tau, sigma) -> the seeds' sample standard
        deviation at each row (an ensemble's ``*_std`` columns); None when
        the spread is known as a band only (two samples).
    band : dict
        Quantity -> (low, high) arrays per row, drawn behind the curves
        (NaN where not known).
    label : str
        What the band is, for the figures' legend.

    Examples
    --------
    >>> s = SeedSpread.of_std({"tau": np.array([0.0, 0.1])}, {"tau": np.array([1.0, 2.0])}, "mean +- 1 std")
    >>> s.band["tau"][0]          # the low edge
    array([1. , 1.9])
    """

    std: dict | None
    band: dict
    label: str

    @classmethod
    def of_std(cls, std: dict, mean: dict, label: str) -> "SeedSpread":
        """The spread of an ensemble leg: its std, the band mean +- 1 std."""
        return cls(std, {q: (mean[q] - s, mean[q] + s) for q, s in std.items()}, label)

    def take(self, idx) -> "SeedSpread":
        """The same rows as PathData.subsample keeps."""
        return SeedSpread(None if self.std is None else {q: v[idx] for q, v in self.std.items()},
                          {q: (lo[idx], hi[idx]) for q, (lo, hi) in self.band.items()}, self.label)


@dataclass
class PathData:
    """One measured leg in the contract layout, with its kind."""

    name: str
    kind: str
    gamma: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    stiffness: float = 0.0
    info: dict = field(default_factory=dict)
    #: the leg this one continues from: (parent PathData, the parent's control
    #: value at this leg's start), from the index's "before" (link_history);
    #: None for a leg from the virgin sample or of unknown history
    parent: tuple | None = None
    #: factor on this leg's residuals in a calibration (index.json "weight", default 1)
    weight: float = 1.0
    #: the seeds' scatter about this leg (an ensemble's mean leg, or set by
    #: `validate --spread-with`); None for a single sample
    spread: SeedSpread | None = None
    #: a reversal leg's turning points: the rows where its control changes
    #: direction (each ends one stretch and starts the next); () for a monotonic leg
    turns: tuple = ()

    @property
    def control(self) -> np.ndarray:
        return self.u if self.kind == "CTD" else self.gamma

    @property
    def distance(self) -> np.ndarray:
        """The control's distance travelled from the first row (mm), per row:
        on a reversal leg it grows on every stretch, where the control goes back."""
        return np.concatenate(([0.0], np.cumsum(np.abs(np.diff(self.control)))))

    @property
    def outputs(self) -> tuple:
        """The two predicted quantities of this kind of path."""
        return {"CTD": ("tau", "sigma"), "CND": ("tau", "sigma"), "CNL": ("tau", "u"),
                "CNS": ("tau", "sigma")}[self.kind]

    def __len__(self):
        return len(self.gamma)

    def subsample(self, max_points: int | None) -> "PathData":
        """At most max_points rows, evenly spread in the control variable
        (first and last row kept); consecutive repeats of the control dropped.
        A reversal leg's rows are spread evenly in the distance travelled,
        its turning rows kept."""
        if self.turns:
            return self._subsample_reversal(max_points)
        c = self.control
        keep = np.ones(len(c), bool)
        keep[1:] = np.diff(c) != 0
        idx = np.flatnonzero(keep)
        if max_points and len(idx) > max_points:
            cc = c[idx]
            targets = np.linspace(cc[0], cc[-1], max_points)
            order = np.argsort(cc) if cc[-1] >= cc[0] else np.argsort(-cc)
            pos = np.searchsorted(cc[order] if cc[-1] >= cc[0] else -cc[order],
                                  targets if cc[-1] >= cc[0] else -targets)
            pos = np.clip(pos, 0, len(idx) - 1)
            sel = np.unique(np.concatenate(([0], order[pos], [len(idx) - 1])))
            idx = idx[sel]
        return self._take(idx)

    def _subsample_reversal(self, max_points: int | None) -> "PathData":
        s = self.distance
        keep = np.ones(len(s), bool)
        keep[1:] = np.diff(s) != 0
        keep[list(self.turns)] = True
        idx = np.flatnonzero(keep)
        if max_points and len(idx) > max_points:
            pos = np.clip(np.searchsorted(s[idx], np.linspace(0.0, s[-1], max_points)), 0, len(idx) - 1)
            idx = np.unique(np.concatenate(([0], idx[pos], self.turns, [len(s) - 1]))).astype(int)
        return self._take(idx)

    def stretches(self) -> list:
        """A reversal leg's monotonic stretches, each a leg of its own, in
        order: named ``NAME:k`` (k = 0, 1, ...), consecutive ones sharing the
        turning row, each after the first continuing from the one before it
        (`parent`: a replay starts from the internal state the relation
        reached there), the weight and the seed spread kept. [self] for a
        monotonic leg."""
        if not self.turns:
            return [self]
        cuts = [0, *self.turns, len(self) - 1]
        out = []
        for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
            idx = np.arange(a, b + 1)
            parent = self.parent if k == 0 else (out[-1], float(out[-1].control[-1]))
            out.append(PathData(f"{self.name}:{k}", self.kind, self.gamma[idx], self.u[idx], self.tau[idx],
                                self.sigma[idx], self.stiffness, self.info, parent, self.weight,
                                None if self.spread is None else self.spread.take(idx)))
        return out

    def _take(self, idx) -> "PathData":
        """The rows idx (increasing) of this leg, its turning rows renumbered."""
        where = {int(r): k for k, r in enumerate(idx)}
        return PathData(self.name, self.kind, self.gamma[idx], self.u[idx], self.tau[idx],
                        self.sigma[idx], self.stiffness, self.info, self.parent, self.weight,
                        None if self.spread is None else self.spread.take(idx),
                        tuple(where[t] for t in self.turns))


def _as_arrays(src, name: str) -> dict:
    if isinstance(src, (str, Path)):
        return read_path(src)
    if isinstance(src, PathData):
        return {k: np.asarray(getattr(src, k), float) for k in ("gamma", "u", "tau", "sigma")}
    if hasattr(src, "gamma") and hasattr(src, "tau") and not isinstance(src, dict):  # PathResult
        return {k: np.asarray(getattr(src, k), float) for k in ("gamma", "u", "tau", "sigma")}
    if isinstance(src, dict):
        alias = {"gamma": ("gamma", "gamma_mm"), "u": ("u", "u_mm"), "tau": ("tau", "tau_MPa"),
                 "sigma": ("sigma", "sigma_MPa")}
        out = {}
        for k, names in alias.items():
            hit = next((n for n in names if n in src), None)
            if hit is None:
                raise ValueError(f"{name}: missing column {k} (expected {','.join(HEADER)})")
            out[k] = np.asarray(src[hit], float).ravel()
        return out
    a = np.asarray(src, float)
    if a.ndim != 2 or a.shape[1] != 4:
        raise ValueError(f"{name}: an array path must have shape (n, 4) with columns {','.join(HEADER)}, "
                         f"got {a.shape}")
    return {"gamma": a[:, 0], "u": a[:, 1], "tau": a[:, 2], "sigma": a[:, 3]}


def normalized_rms(path: PathData, pred: dict) -> dict:
    """RMS of (relation - data) over the path's rows after the first, divided
    by the range of the data quantity (validation measure): dict quantity -> value."""
    out = {}
    for q in path.outputs:
        d = getattr(path, q)[1:]
        rng = float(np.ptp(getattr(path, q)))
        e = np.asarray(pred[q])[1:] - d
        out[q] = float(np.sqrt(np.mean(e ** 2)) / rng) if rng > 0 else float("nan")
    return out


def load_path(src, kind: str, name: str | None = None, stiffness: float | None = None,  # noqa: PLR0913
              info: dict | None = None, reversal: bool = False) -> PathData:
    """A path from a CSV file (contract layout), a dict of arrays (keys
    gamma, u, tau, sigma or the CSV headers), an (n, 4) array, a PathResult or
    a PathData; checked: all columns present, same length, finite, at least
    MIN_POINTS rows, control variable (u for CTD, gamma otherwise) monotonic
    and moving. With `reversal` (a shear reversal leg) the control may turn
    back: its stretches are found and each is checked monotonic instead
    (`reversal_stretches`), the turning rows kept in `turns`. Errors are
    ValueError naming the file (or `name`)."""
    kind = str(kind).upper()
    if kind not in KINDS:
        raise ValueError(f"path kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if name is None:
        name = str(src) if isinstance(src, (str, Path)) else getattr(src, "name", f"<{kind} array>")
    d = _as_arrays(src, name)
    _check_columns(d, name)
    if stiffness is None and isinstance(src, PathData):
        stiffness = src.stiffness
    p = PathData(name, kind, d["gamma"], d["u"], d["tau"], d["sigma"], float(stiffness or 0.0), dict(info or {}),
                 weight=float((info or {}).get("weight", getattr(src, "weight", 1.0))))
    if reversal:
        reversal_stretches(p)
    else:
        _monotonic_control(p)
    if kind == "CNS" and not (p.stiffness >= 0.0 and math.isfinite(p.stiffness)):
        raise ValueError(f"{name}: CNS needs a normal stiffness K >= 0, got {p.stiffness}")
    _check_normal_sign(p)
    if isinstance(src, PathData):
        p.spread = src.spread
    elif isinstance(src, (str, Path)) and (std := read_std(src)) is not None:
        p.spread = SeedSpread.of_std(std, {q: getattr(p, q) for q in std}, "seed mean +- 1 std")
    if p.sigma.max() <= 0.0 and p.sigma.min() < 0.0:
        raise Refusal(f"{name}: sigma: negative on every row (largest {p.sigma.max():g}); compression is "
                      "positive in this layout (the paper's signs)")
    if isinstance(src, (str, Path)) and np.abs(p.sigma).max() > MAX_SIGMA_MPA:
        raise Refusal(f"{name}: sigma_MPa: reaches {np.abs(p.sigma).max():g}, above {MAX_SIGMA_MPA:g}: the "
                      "layout is in MPa and mm (these values look like kPa or Pa)")
    return p


def _check_columns(d: dict, name: str) -> None:
    """All columns of the same length, finite, at least MIN_POINTS rows."""
    n = {k: len(v) for k, v in d.items()}
    if len(set(n.values())) != 1:
        raise ValueError(f"{name}: columns have different lengths {n}")
    for k, v in d.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ValueError(f"{name}: non-finite value (NaN or inf) in column {k} at data row {bad[0] + 1}")
    rows = len(d["gamma"])
    if rows < MIN_POINTS:
        raise ValueError(f"{name}: too few points: {rows} rows, calibration needs at least {MIN_POINTS}")


def _monotonic_control(p: PathData) -> None:
    """The control variable (u for CTD, gamma otherwise) moves one way: a
    jitter within MONOTONIC_JITTER of its span is smoothed out in p, a larger
    step back refused."""
    cname = "u" if p.kind == "CTD" else "gamma"
    if p.control[-1] == p.control[0]:
        raise ValueError(f"{p.name}: the control variable {cname} of a {p.kind} path does not move "
                         f"(first = last = {p.control[0]:g})")
    smooth = _monotone(p.control, 0, len(p.control) - 1, lambda i: (
        f"{p.name}: control variable {cname} of a {p.kind} path is not monotonic: {p.control[i]:g} -> "
        f"{p.control[i + 1]:g} at data rows {i + 1}-{i + 2} (one leg per file: split loading and unloading)"))
    if p.kind == "CTD":
        p.u = smooth
    else:
        p.gamma = smooth


def _monotone(c: np.ndarray, first: int, last: int, message) -> np.ndarray:
    """c[first:last + 1] as it moves one way (from its first to its last
    value): a step back of less than MONOTONIC_JITTER x that span below the
    running extreme is smoothed out (the running max/min replaces it), a
    larger one is a ValueError(message(i)), i the row (of c) before the step.
    Returns c with that stretch smoothed."""
    seg = c[first:last + 1]
    sgn = math.copysign(1.0, seg[-1] - seg[0])
    env = sgn * np.maximum.accumulate(sgn * seg)
    back = np.flatnonzero(sgn * (env - seg) > MONOTONIC_JITTER * abs(seg[-1] - seg[0]))
    if back.size:
        raise ValueError(message(first + max(int(back[0]) - 1, 0)))
    out = c.copy()
    out[first:last + 1] = env
    return out


def reversal_stretches(p: PathData) -> None:
    """A shear reversal leg's stretches: p.turns set to the rows where gamma
    changes direction, each stretch's gamma checked monotonic, its jitter
    smoothed out as on a monotonic leg.

    A turn is where gamma goes back from its running extreme by more than
    kinds.TURN_BACK x the leg's range of gamma (`kinds.split_legs`, the lab
    import's rule); within a stretch, a step back of up to MONOTONIC_JITTER
    x the stretch's span is jitter. Anything between (gamma going back and
    forth inside a stretch, a turn and a turn again within fewer than
    kinds.MIN_LEG_ROWS rows) is refused: it is neither noise nor a reversal.

    Parameters
    ----------
    p : PathData
        The leg as read (modified in place).

    Raises
    ------
    ValueError
        Naming the leg and the data rows where gamma goes back inside a
        stretch; or a leg whose gamma never turns back.

    Examples
    --------
    >>> from infilljoint.data import PathData, reversal_stretches
    >>> g = np.array([0.0, 1.0, 2.0, 1.5, 1.0, 2.0, 3.0])
    >>> p = PathData("rev", "CND", g, 0 * g, 0 * g, 5.0 + 0 * g)
    >>> reversal_stretches(p)
    >>> p.turns
    (2, 4)
    """
    from .kinds import TURN_BACK, split_legs

    c = p.control
    cname = "u" if p.kind == "CTD" else "gamma"
    pieces = split_legs(c)
    if len(pieces) < 2:
        raise ValueError(f"{p.name}: {cname}: a shear reversal leg (reversal_*) whose {cname} never turns back "
                         f"by more than {TURN_BACK:g} x its range ({np.ptp(c):g} mm)")
    for k, sl in enumerate(pieces):
        a, b = sl.start, sl.stop - 1

        def message(i, k=k, a=a, b=b, c=c):
            return (f"{p.name}: {cname} goes back inside stretch {k + 1} ({cname} {c[a]:g} -> {c[b]:g} mm, data "
                    f"rows {a + 1}-{b + 1}): {c[i]:g} -> {c[i + 1]:g} at data rows {i + 1}-{i + 2}, more than "
                    f"jitter ({MONOTONIC_JITTER:g} x the stretch), less than a turn ({TURN_BACK:g} x the "
                    "leg's range) or turning twice within a few rows")
        c = _monotone(c, a, b, message)
    if p.kind == "CTD":
        p.u = c
    else:
        p.gamma = c
    p.turns = tuple(sl.stop - 1 for sl in pieces[:-1])


def _check_normal_sign(p: PathData) -> None:
    """u > 0 is closure in this layout: on a CTD leg sigma rises with u, on
    a CNS leg sigma = sigma0 - K (u - u0) falls with it. A leg where the
    line of sigma against u has the other sign (R^2 > 0.9, sigma moving by
    more than 5 %) counts dilation positive: refused."""
    if p.kind not in ("CTD", "CNS") or np.ptp(p.sigma) <= 0.05 * max(float(np.max(np.abs(p.sigma))), 1e-300):
        return
    K, r2 = linear_stiffness(p.u, p.sigma)
    if r2 > 0.9 and K > 0 and p.kind == "CTD":
        raise Refusal(f"{p.name}: u_mm: sigma rises as u falls on this CTD leg: u > 0 is closure in this layout "
                      "(the file counts dilation positive: flip u, or use infilljoint import --dilation-positive)")
    if r2 > 0.9 and K < 0 and p.kind == "CNS":
        raise Refusal(f"{p.name}: u_mm: sigma rises with u on this CNS leg (slope {-K:.3g} MPa/mm): u > 0 is "
                      "closure in this layout (the file counts dilation positive: flip u, or use infilljoint "
                      "import --dilation-positive)")


def _kind_from_name(name: str) -> str | None:
    low = Path(name).name.lower()
    for k in ("ctd", "cnd", "cnl", "cns"):
        if low.startswith(k) or f"_{k}" in low or f"-{k}" in low:
            return k.upper()
    return None


_NUMBER, _TEXT, _HISTORY = "a number", "a string", "a string or a list of strings"
#: keys of an index.json entry and what each must be (stresses in MPa,
#: lengths in mm, K in MPa/mm: the unit is fixed by the key, never a string);
#: any other key is refused, so a typo cannot silently drop a figure
INDEX_KEYS = {
    "file": _TEXT, "kind": _TEXT,
    "sigma0": _NUMBER, "sigma0_MPa": _NUMBER, "sigma_target_MPa": _NUMBER, "sigma_nominal_MPa": _NUMBER,
    "gamma0_mm": _NUMBER, "u0_mm": _NUMBER, "tau0_MPa": _NUMBER, "rows": _NUMBER,
    "K": _NUMBER, "K_MPa_per_mm": _NUMBER,
    "branch": _TEXT, "direction": _TEXT, "history": _HISTORY, "before": _HISTORY,
    "weight": _NUMBER,
}
#: keys that are stresses in MPa: a value above MAX_SIGMA_MPA is in kPa or Pa
_STRESS_KEYS = ("sigma0", "sigma0_MPa", "sigma_target_MPa", "sigma_nominal_MPa", "tau0_MPa")


def _check_entry(where: str, e) -> dict:
    if not isinstance(e, dict):
        raise Refusal(f"{where}: must be an object with at least file and kind, got {json.dumps(e)}")
    for k, v in e.items():
        rule = INDEX_KEYS.get(k)
        if rule is None:
            raise Refusal(f"{where}: {k}: unknown key (known: {', '.join(INDEX_KEYS)})")
        ok = (is_number(v) if rule is _NUMBER else isinstance(v, str) if rule is _TEXT
              else isinstance(v, str) or (isinstance(v, list) and all(isinstance(x, str) for x in v)))
        if not ok:
            unit = {"K": " in MPa/mm", "K_MPa_per_mm": " in MPa/mm", "sigma0": " in MPa"}.get(k, "")
            raise Refusal(f"{where}: {k}: must be {rule}{unit} (the unit is fixed by the key), got {json.dumps(v)}")
    for k in _STRESS_KEYS:
        if k in e and abs(e[k]) > MAX_SIGMA_MPA:
            raise Refusal(f"{where}: {k}: {e[k]:g} is above {MAX_SIGMA_MPA:g}: index.json stresses are in MPa "
                          "(this looks like kPa or Pa)")
    if "weight" in e and not e["weight"] >= 0:
        raise Refusal(f"{where}: weight: must be >= 0 (a factor on the leg's residuals), got {e['weight']:g}")
    for k in ("file", "kind"):
        if k not in e:
            raise Refusal(f"{where}: {k}: missing (each entry names its file and its kind)")
    kind = e["kind"].upper()
    if kind not in KINDS:
        raise Refusal(f"{where}: kind: must be one of {', '.join(KINDS)}, got {e['kind']!r}")
    K = [e[k] for k in ("K", "K_MPa_per_mm") if k in e]
    if kind == "CNS" and not K:
        raise Refusal(f"{where}: K: missing; a CNS leg needs its normal stiffness K_MPa_per_mm >= 0")
    if any(k < 0 for k in K) or (kind != "CNS" and any(k != 0 for k in K)):
        raise Refusal(f"{where}: K: must be >= 0 for a CNS leg and absent or 0 for a {kind} leg, got {K[0]}")
    return dict(e, kind=kind)


class _DuplicateKey(Exception):
    """A JSON object with a key twice (json keeps the last silently)."""


def _unique_keys(pairs):
    d = {}
    for k, v in pairs:
        if k in d:
            raise _DuplicateKey(json.dumps(k))
        d[k] = v
    return d


def read_index(index_file: Path) -> list:
    """The entries of an index.json: a list of objects, or an object whose
    "files" is that list (its other keys are free metadata). Every entry is
    checked (INDEX_KEYS, a known kind, an existing CSV file in the folder);
    a bad entry is a Refusal naming the file, the entry and the key."""
    index_file = Path(index_file)
    try:
        meta = json.loads(index_file.read_text(encoding="utf-8-sig"), object_pairs_hook=_unique_keys)
    except _DuplicateKey as e:
        raise Refusal(f"{index_file}: key {e} appears twice in one object (which one is meant?)") from None
    except (UnicodeDecodeError, ValueError) as e:
        raise Refusal(f"{index_file}: not valid JSON ({e})") from None
    entries = meta.get("files") if isinstance(meta, dict) else meta
    if not isinstance(entries, list):
        raise Refusal(f"{index_file}: must be a list of entries or an object with a list \"files\", "
                      f"got {type(entries).__name__ if entries is not None else 'null'}")
    out, seen = [], set()
    for i, raw in enumerate(entries):
        name = raw.get("file") if isinstance(raw, dict) else None
        e = _check_entry(f"{index_file}: entry {i}" + (f" ({name})" if isinstance(name, str) else ""), raw)
        f = index_file.parent / e["file"]
        if f.suffix.lower() != ".csv":
            raise Refusal(f"{index_file}: entry {i}: file: must be a .csv file, got {e['file']!r}")
        if not f.is_file():
            raise Refusal(f"{index_file}: entry {i}: file: {f} does not exist")
        if f.resolve() in seen:
            raise Refusal(f"{index_file}: entry {i}: file: {e['file']} is listed twice")
        seen.add(f.resolve())
        out.append(e)
    return out


def _stiffness(info: dict) -> float:
    return float(info.get("K", info.get("K_MPa_per_mm", 0.0)))


def load_dataset(data_dir, include_checks: bool = False, notes: list | None = None,
                 reversal: bool = False) -> list:
    """The legs of a data folder as PathData: kinds and figures from
    index.json (see read_index) or, without one, from the file names (ctd_*,
    cnd_*, cnl_*, cns_*). Files named ratecheck* (rate-convergence repeats)
    are not used unless include_checks, reversal* (shear reversals, listed in
    index.json) unless `reversal` (then read with their stretches, `turns`);
    each CSV file not used is named in
    `notes` (if given) with the reason. Raises Refusal / ValueError naming
    the file for a bad folder, entry or leg."""
    data_dir = Path(data_dir)
    if data_dir.is_file():
        return load_files([data_dir])
    if not data_dir.is_dir():
        raise Refusal(f"{data_dir}: data folder: no such folder")
    index = data_dir / "index.json"
    notes = [] if notes is None else notes
    paths = []
    if index.exists():
        listed = set()
        for e in read_index(index):
            f = data_dir / e["file"]
            listed.add(f.resolve())
            rev = f.name.startswith(REVERSAL_PREFIX)
            if rev and not reversal:
                notes.append(f"{f}: not used: a shear reversal (gamma goes back within the leg), "
                             "not read as a monotonic leg")
                continue
            if not include_checks and f.name.startswith(CHECK_PREFIXES):
                notes.append(f"{f}: not used: a rate-convergence check (the same path at another rate)")
                continue
            paths.append(load_path(f, e["kind"], name=str(f), stiffness=_stiffness(e), info=e, reversal=rev))
        notes += [f"{f}: not used: not listed in {index}" for f in sorted(data_dir.glob("*.csv"))
                  if f.resolve() not in listed]
        link_history(paths, notes)
    else:
        paths = load_files(sorted(data_dir.glob("*.csv")))
    if not paths:
        raise Refusal(f"{data_dir}: data folder: no CTD/CND/CNL/CNS legs found (index.json or ctd_/cnd_/cnl_/cns_*.csv)")
    return paths


def load_files(files) -> list:
    """Legs from explicit CSV files; the kind comes from an index.json next to
    the file when it lists it, else from the file name."""
    out = []
    for f in map(Path, files):
        info = {}
        idx = f.parent / "index.json"
        if idx.exists():
            info = next((e for e in read_index(idx) if Path(e["file"]).name == f.name), {})
        kind = info.get("kind") or _kind_from_name(f.name)
        if kind is None:
            raise Refusal(f"{f}: kind: cannot tell the kind of path (CTD/CND/CNL/CNS): list it in index.json "
                          "or start its name with ctd_, cnd_, cnl_ or cns_")
        out.append(load_path(f, kind, name=str(f), stiffness=_stiffness(info), info=info))
    link_history(out)
    return out


VIRGIN = "virgin sample"
_BEFORE = re.compile(r"^\s*(?P<leg>[^\s]+?)(?:\.csv)?(?:\s+up to\s+.*)?\s*$")


def link_history(paths: list, notes: list | None = None) -> None:
    """Sets each leg's `parent` from the last item of its index entry's
    "before" (the deck's history: "virgin sample", "LEG", or "LEG up to
    gamma=X mm" / "LEG up to sigma=X MPa", LEG a file name without .csv):
    the parent leg among `paths` and the parent's control value at this
    leg's first row (u for a CTD parent, gamma otherwise), where the parent
    is cut. A parent not among the paths leaves parent None (its start is
    then replayed without history; named in `notes`). Cycles are refused."""
    by_stem = {Path(p.name).stem: p for p in paths}
    for p in paths:
        before = p.info.get("before")
        if isinstance(before, str):
            before = [before]
        if not before or before[-1].strip().lower() == VIRGIN:
            continue
        m = _BEFORE.match(before[-1])
        parent = by_stem.get(m.group("leg")) if m else None
        if parent is None or parent is p:
            if notes is not None:
                notes.append(f"{p.name}: history: the leg before it, {before[-1]!r}, is not among the data; "
                             "its start is replayed without the internal state (sliding) of that history")
            continue
        cut = float(p.u[0] if parent.kind == "CTD" else p.gamma[0])
        p.parent = (parent, cut)
    for p in paths:  # a cycle would make the replay of the history recurse forever
        seen, q = {id(p)}, p.parent
        while q is not None:
            if id(q[0]) in seen:
                raise Refusal(f"{p.name}: history: the \"before\" entries form a cycle through {q[0].name}")
            seen.add(id(q[0]))
            q = q[0].parent


def sigma0_of(p: PathData) -> float:
    """The leg's nominal initial normal stress: from its index entry, else its first row."""
    for k in ("sigma_target_MPa", "sigma0", "sigma0_MPa"):
        if k in p.info:
            return float(p.info[k])
    return float(p.sigma[0])
