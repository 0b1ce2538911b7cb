"""The DEM's own scatter as the yardstick: what calibration and validation
make of the seed spread a leg carries (data.SeedSpread).

An ensemble folder (`infilljoint dem ensemble`) holds per leg the seed mean
and, beside each column, the seeds' sample standard deviation (``*_std``);
its metadata.json lists the seeds.

* Calibration (`row_weights`, `weighted`; the relation and the Coulomb-slip
  joint alike): within each leg and fitted quantity, a row's
  residual is weighted by 1 / max(std, SPREAD_FLOOR x the RMS std of that
  leg and quantity), the weights scaled to RMS 1. Between legs and
  quantities nothing changes: each still counts as much as without a
  spread (the calibration's rule, and a leg's index.json weight), so the
  spread says which rows of a leg the seeds agree on, not which leg
  matters. A leg without a spread (one sample) is fitted as before, bit for
  bit.
* Validation (`validation_spread`): the seed spread of a leg, measured as
  its validation error is: RMS over the seeds and the leg's rows of (one
  seed - the mean of the other seeds), divided by the range of the data's
  quantity (`data.normalized_rms`). On an ensemble's common grid that is
  sqrt(N / (N - 1)) x the RMS of the ``*_std`` column (N seeds; the identity
  x_k - mean_others = N / (N - 1) (x_k - mean)). Of two single-sample folders
  (``validate A --spread-with B``) it is `dem check A --against B`'s
  measure: B's leg against A's, over A's range (for two samples the same
  from either side but for the range). A shear reversal leg (gamma goes
  back) is compared in the same measure on the gamma distance travelled,
  and an ensemble grids it on that distance too.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .data import PathData, SeedSpread, load_dataset, normalized_rms
from .outputs import Refusal

#: a row's spread weight is 1 / max(std, SPREAD_FLOOR x the leg's RMS std): a row
#: weighs at most twice a row of the leg's typical spread. With the few seeds of an
#: ensemble a row's sample std is itself uncertain (of 2 seeds, below half the true
#: std on 38 % of the rows, zero where the two curves cross): beyond 2x the weights
#: would follow that sampling noise of the std, not the DEM
SPREAD_FLOOR = 0.5


def row_weights(p: PathData, outputs) -> list | None:
    """The spread weights of one leg's rows after the first, per fitted quantity.

    Parameters
    ----------
    p : PathData
        A leg (subsampled as fitted), with or without a seed spread.
    outputs : sequence of str
        The quantities fitted on it (tau, u, sigma).

    Returns
    -------
    list or None
        Per quantity an array of len(p) - 1 weights of RMS 1, or None for a
        quantity whose spread is zero throughout; None for a leg without a
        spread (its residuals stay as they are).

    Examples
    --------
    >>> from infilljoint.data import load_path
    >>> w = row_weights(load_path("ens/cnl_sigma05.csv", "CNL"), ("tau", "u"))   # doctest: +SKIP
    >>> float(np.sqrt(np.mean(w[0] ** 2)))                                        # doctest: +SKIP
    1.0
    """
    if p.spread is None or p.spread.std is None:
        return None
    out = []
    for q in outputs:
        s = np.asarray(p.spread.std[q], float)[1:]
        typical = float(np.sqrt(np.mean(s ** 2))) if len(s) else 0.0
        if not typical > 0.0:       # no spread to weigh by (a stand-in's identical seeds)
            out.append(None)
            continue
        w = 1.0 / np.maximum(s, SPREAD_FLOOR * typical)
        out.append(w / np.sqrt(np.mean(w ** 2)))
    return None if all(w is None for w in out) else out


def weighted(res: list, weights) -> list:
    """One leg's residuals (calibration.residuals: an array per quantity)
    times its row weights (`row_weights`); `res` itself for None.

    Parameters
    ----------
    res : list of ndarray
        The residuals of the rows after the first, per fitted quantity.
    weights : list or None
        `row_weights` of the leg, for the same quantities.

    Returns
    -------
    list of ndarray

    Examples
    --------
    >>> weighted([np.ones(2)], [np.array([0.5, 2.0])])
    [array([0.5, 2. ])]
    """
    if weights is None:
        return res
    return [r if w is None else r * w for r, w in zip(res, weights)]


def ensemble_seeds(data_dir) -> list | None:
    """The seeds in an ensemble folder's mean (its metadata.json's ``seeds``;
    their runs are in its seedS/ folders), None if data_dir is not an
    ensemble folder.

    Parameters
    ----------
    data_dir : str or Path
        A data folder, or a file in one.

    Returns
    -------
    list or None

    Examples
    --------
    >>> ensemble_seeds("data/dem")         # one sample     # doctest: +SKIP
    """
    from .dem.ensemble import GENERATOR

    d = Path(data_dir)
    meta = (d if d.is_dir() else d.parent) / "metadata.json"
    try:
        m = json.loads(meta.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(m, dict) or m.get("generator") != GENERATOR or not isinstance(m.get("seeds"), list):
        return None
    return m["seeds"]


def _ensemble_nrms(p: PathData, n_seeds: int) -> dict:
    """The seed spread of an ensemble leg in the validation measure:
    sqrt(N / (N - 1)) x RMS of its std over the rows after the first / range
    of the mean, per quantity of p.outputs (None where the range is zero)."""
    out = {}
    for q in p.outputs:
        s = np.asarray(p.spread.std[q], float)[1:]
        rng = float(np.ptp(getattr(p, q)))
        out[q] = (math.sqrt(n_seeds / (n_seeds - 1.0)) * float(np.sqrt(np.mean(s ** 2))) / rng
                  if rng > 0 else None)
    return out


def _two_samples(val: list, data_dir, other) -> dict:
    """--spread-with: per validation leg `dem check DATA_DIR --against OTHER`'s
    measure, and on each leg the band between the two samples."""
    from .dem import scatter

    rows = scatter.leg_differences(data_dir, other)
    by_leg = {}
    for r in rows:
        by_leg.setdefault(r["leg"], {})[r["quantity"]] = r["nrms"]
    theirs = {Path(b.name).name: b for b in load_dataset(other, reversal=True)}
    legs = {}
    for p in val:
        name = Path(p.name).name
        legs[name] = {q: by_leg.get(Path(name).stem, {}).get(q) for q in p.outputs}
        b = theirs.get(name)
        if b is not None and b.kind == p.kind and bool(b.turns) == bool(p.turns):
            on, inside = (_on_distance if p.turns else scatter.on_rows)(p, b)
            if p.turns and inside.sum() >= 3:   # dem check leaves reversal legs out: measured here alike
                sub = PathData(p.name, p.kind, *(getattr(p, k)[inside] for k in ("gamma", "u", "tau", "sigma")))
                legs[name] = normalized_rms(sub, {q: v[inside] for q, v in on.items()})
            band = {}
            for q, v in on.items():
                a = getattr(p, q)
                band[q] = (np.where(inside, np.minimum(a, v), np.nan), np.where(inside, np.maximum(a, v), np.nan))
            p.spread = SeedSpread(None, band, f"between the two samples ({Path(other).name})")
    return legs


def _on_distance(a: PathData, b: PathData) -> tuple:
    """B's reversal leg read at A's rows on the gamma distance travelled from
    each leg's start (as scatter.on_rows reads a monotonic leg on its
    control): ({quantity: values}, mask of A's rows within B's distance)."""
    sa, sb = a.distance, b.distance
    return ({q: np.interp(sa, sb, getattr(b, q)) for q in ("gamma", "u", "tau", "sigma")},
            sa <= float(sb[-1]))


def validation_spread(val: list, data_dir, spread_with=None) -> dict:
    """The seed spread of each validation leg (see the module's text).

    Parameters
    ----------
    val : list of PathData
        The validation legs of data_dir. With `spread_with`, each leg the
        other folder also holds gets the band between the two samples
        (its ``spread``), which the figures draw.
    data_dir : str or Path
        The folder validated: an ensemble folder (its ``*_std`` columns and
        metadata.json's seeds) or a single sample.
    spread_with : str or Path, optional
        A second single-sample folder of the same deck (another seed).

    Returns
    -------
    dict
        ``known`` (bool), ``source`` (how it was measured) or ``why`` (why
        not known), ``seeds`` (int or None), ``legs``: leg file name ->
        {quantity: spread or None (that leg or quantity not known)}, and,
        when known, ``unknown_legs``: why a leg may have none.

    Raises
    ------
    Refusal
        `spread_with` given for an ensemble folder (its spread is in its
        own columns).

    Examples
    --------
    >>> validation_spread(val, "data/dem", "data/dem_seed2_tuned")["legs"]["cnl_sigma10.csv"]  # doctest: +SKIP
    {'tau': 0.0876, 'u': 0.235}
    """
    with_std = [p for p in val if p.spread is not None and p.spread.std is not None]
    seeds = ensemble_seeds(data_dir)
    n = None if seeds is None else len(seeds)
    if spread_with is not None:
        if with_std or n is not None:
            raise Refusal(f"--spread-with {spread_with}: {data_dir} is an ensemble folder (its seed spread is in "
                          "its *_std columns); --spread-with is for a single-sample folder")
        return {"known": True, "seeds": 2, "legs": _two_samples(val, data_dir, spread_with),
                "unknown_legs": f"not in {spread_with}, or too short there",
                "source": f"{spread_with} against {data_dir}: RMS of the difference / range of {data_dir}'s "
                          "quantity (infilljoint dem check --against)"}
    if not with_std:
        return {"known": False, "seeds": None, "legs": {},
                "why": f"{data_dir} is one sample: the seed spread is not known (an ensemble folder from "
                       "infilljoint dem ensemble, or --spread-with DIR of another seed, gives it)"}
    if n is None or n < 2:
        return {"known": False, "seeds": None, "legs": {},
                "why": f"{data_dir}: its legs have *_std columns but its metadata.json names no ensemble's seeds "
                       "(generator, seeds): the seed spread is not known"}
    return {"known": True, "seeds": n,
            "legs": {Path(p.name).name: _ensemble_nrms(p, n) for p in with_std},
            "unknown_legs": "no *_std columns",
            "source": f"the {n} seeds of {data_dir}: RMS over the seeds of one seed - the mean of the others / "
                      "range of the mean (sqrt(N/(N-1)) x RMS of the *_std column)"}
