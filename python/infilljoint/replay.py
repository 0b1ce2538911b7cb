"""The relation replayed along a measured path, from the path's first row,
with the path's control variable prescribed; and the error measure of a
replay against the data."""
from __future__ import annotations

import numpy as np

from . import _core
from .data import PathData
from .paths import CND, CNL, CNS, CTD

TAU0_NOISE = 0.01           # |tau0| below this x max sigma of the path is taken as 0


def leg_for(kind: str, target: float, K: float):
    """The path leg of a measured leg's kind (CTD, CND, CNL, CNS with its
    stiffness K in MPa/mm) to a total target (u for CTD, gamma otherwise;
    below the current value it runs backwards)."""
    if kind == "CTD":
        return CTD(u=target)
    if kind == "CND":
        return CND(gamma=target)
    if kind == "CNL":
        return CNL(gamma=target)
    return CNS(gamma=target, stiffness=K)


def start_state(path: PathData, p, tol: float = 1e-6) -> tuple:
    """(tau, sigma, u, gamma, opening, slide) of the path's first row, made
    admissible: sigma < 0 -> 0; |tau| below TAU0_NOISE x the path's largest
    sigma -> 0 (the measurement noise of a nominally unsheared state, which
    the relation would otherwise amplify through G_u f(x)); tau clipped onto
    the Mohr-Coulomb line of parameters p at that sigma and sliding (curved
    with the extensions: friction_line). The internal state the data do not
    show (the sliding on the line, an opening) is that of the relation
    replayed along the leg's history (history_state)."""
    sigma0 = max(float(path.sigma[0]), 0.0)
    tau0 = float(path.tau[0])
    if abs(tau0) <= TAU0_NOISE * max(float(np.max(np.abs(path.sigma))), 1e-300):
        tau0 = 0.0
    opening, slide = history_state(path, p, tol)
    t = _core.friction_line(p, sigma0, slide) * sigma0
    tau0 = min(max(tau0, -t), t)
    return (tau0, sigma0, float(path.u[0]), float(path.gamma[0]), opening if sigma0 == 0.0 else 0.0, slide)


HISTORY_CACHE_SIZE = 256
_history_cache: dict = {}


def history_state(path: PathData, p, tol: float = 1e-6) -> tuple:
    """(opening, slide) at the path's first row: the end state of the
    relation (parameters p) replayed along the leg before it (path.parent,
    from the index's "before"), from that leg's own first row and history,
    up to where this leg starts, as one leg (the increments of a straight
    leg can be split or joined: same result to the tolerance). (0, 0) for a
    leg without a known history, and when p has no internal state a history
    could set (the paper's relation from sigma > 0: its only memory, tau /
    sigma, is in the data; sliding counts with the dilatancy extension
    only), so the paper's replay is unchanged. Memoised per parameter set."""
    if path.parent is None or not (p.line_dilatancy > 0.0 or path.sigma[0] <= 0.0):
        return (0.0, 0.0)
    parent, cut = path.parent
    key = (tuple(p.to_dict().values()), id(parent), cut, tol)
    hit = _history_cache.get(key, (None,))[0]
    if hit is None:
        st = start_state(parent, p, tol)
        _g, _u, _t, _s, fin, _st = _core.drive(p, [leg_for(parent.kind, cut, parent.stiffness)._leg()],
                                               _joint(p, st), tol, 1)
        hit = (float(fin.opening), float(fin.slide))
        if len(_history_cache) >= HISTORY_CACHE_SIZE:
            _history_cache.clear()
        _history_cache[key] = (hit, parent)  # the parent held: its id is not reused while cached
    return hit


def replay(p, path: PathData, tol: float = 1e-6) -> dict:
    """The relation's response along `path` from its first row, at the
    path's rows: dict of arrays gamma, u, tau, sigma. The start state is the
    first row made admissible, with the internal state of the leg's history
    (see start_state); the extensions of p, if on, act in the compiled
    relation."""
    targets = path.control[1:]
    legs = [leg_for(path.kind, float(t), path.stiffness)._leg() for t in targets]
    g, u, t, sg, _fin, _st = _core.drive(p, legs, _joint(p, start_state(path, p, tol)), tol, 1)
    return {"gamma": g, "u": u, "tau": t, "sigma": sg}


def _joint(p, state: tuple):
    tau, sigma, u, gamma, opening, slide = state
    return _core.Joint(p, tau=tau, sigma=sigma, u=u, gamma=gamma, opening=opening, slide=slide)


