"""What a calibration's data determine: the Jacobian at the start point
(parameters it cannot see, or sees only in combination, are held there), the
identifiability at the optimum (uncertainties, correlations, what moved
without being determined), parameters that end on a bound, and the lab test
that would determine each parameter."""
from __future__ import annotations

import numpy as np

NO_SENSITIVITY = "no sensitivity: its Jacobian column is ~zero on these paths"
NO_FRICTION_PATH = ("no CNL or CNS shear among the paths: CND never reaches the Mohr-Coulomb line "
                    "(paper, section 3.3)")


#: the lab test that determines each parameter (docs/calibration.md, "Which
#: paths determine which parameters", and the relation's moduli)
DETERMINED_BY = {
    "N_u0": "a normal loading test (virgin CTD, shear displacement held)",
    "normal_unload_ratio": "a normal unloading test (CTD unloading), or CNL/CNS shears",
    "normal_exponent": "a virgin normal loading test over a wide stress range",
    "N_gamma0": "CND shears (constant normal displacement) at several normal stresses: the initial fall of sigma",
    "N_gamma_dil": "CND shears beyond the contractant-dilatant transition",
    "G_gamma0": "CND, CNL or CNS shears: the initial slope of tau",
    "G_gammaf": "CNL or CNS shears that reach the friction line",
    "phi_c_deg": "CND shears at several normal stresses: tau/sigma at the minimum of sigma",
    "phi_deg": "a CNL or CNS shear that reaches the friction line",
    "N_uf": "a normal loading or unloading test (CTD) from a sheared state",
    "G_u_max_plus": "a normal loading test (CTD) from a sheared state",
    "G_u_max_minus": "a normal unloading test (CTD) from a sheared state",
    "dilatancy_unload_ratio": "CNL or CNS shears (their normal control mixes loading and unloading), "
                              "shear unload-reload legs",
    "stiffness_decay_base": "CNL or CNS shears (the approach of tau to the line)",
    "sigma_ref": "none: it only sets the unit of N_u0 and N_uf (hold it)",
    "dphi_deg": "CNL or CNS shears at several normal stresses",
    "G_gamma0_exponent": "CND shears at several normal stresses",
    "G_gammaf_exponent": "CNL or CNS shears at several normal stresses",
    "line_dilatancy": "CNL shears to large gamma (dilation on the line)",
    "dilatancy_slide": "CNL shears to large gamma (the decay of the dilation)",
    "stress_dilatancy": "CNL shears to large gamma (friction against dilation)",
    "dilatancy_below_line": "CNL shears (dilation before the line)",
    "reversal_contraction": "a shear reversal stepping back below phi_c (calibration.reversal_parts)",
    "reversal_stiffness_ratio": "a shear reversal: tau on the way back (calibration.reversal_parts)",
}


def jacobian(fun, x0, xs, hi) -> np.ndarray:
    """Forward-difference Jacobian at x0 (step 1e-3 x_scale, backwards at the upper bound)."""
    f0 = fun(x0)
    J = np.zeros((len(f0), len(x0)))
    for i in range(len(x0)):
        h = 1e-3 * xs[i] * (1.0 if x0[i] + 1e-3 * xs[i] <= hi[i] else -1.0)
        xp = x0.copy()
        xp[i] += h
        J[:, i] = (fun(xp) - f0) / h
    return J


def undetermined_at_start(J, xs, free) -> dict:
    """{index: reason} of the parameters the start point cannot determine:
    a column below 1e-9 (in relative sensitivity: the residuals do not move
    by 1e-9 for a 0.1 % step), or, of each near null direction of the
    normalised columns (singular value < 1e-3 of the largest), the member
    that carries it most (the others of the group stay free: their
    combination is determined)."""
    Js = J * xs
    cn = np.linalg.norm(Js, axis=0)
    cmax = cn.max() if cn.size else 0.0
    held = {i: NO_SENSITIVITY for i in range(J.shape[1]) if not (cn[i] > 1e-6 * max(cmax, 1e-300)) or cn[i] < 1e-9}
    live = [i for i in range(J.shape[1]) if i not in held]
    if len(live) > 1:
        _, sv, vt = np.linalg.svd(Js[:, live] / cn[live], full_matrices=False)
        for k in np.flatnonzero(sv < 1e-3 * sv[0]):
            order = [j for j in np.argsort(-np.abs(vt[k])) if live[j] not in held]
            if not order:
                continue
            i = live[order[0]]
            group = [free[live[j]] for j in np.flatnonzero(np.abs(vt[k]) > 0.2) if live[j] != i]
            held[i] = "collinear at the start with " + (", ".join(group) or "others")
    return held


def bound_warnings(free, act, x, lo, hi) -> list:
    """One line per fitted parameter that ended within 0.1 % of the bound
    range of a bound: the data push it out of the range (units? signs?)."""
    out = []
    for i in act:
        tol = 1e-3 * (hi[i] - lo[i])
        for side, b in (("lower", lo[i]), ("upper", hi[i])):
            if abs(x[i] - b) <= tol:
                out.append(f"{free[i]} = {x[i]:.4g} is on its {side} bound {b:.4g}: the data push it out of its "
                           "range (check the units and signs of the data, or --hold it)")
    return out


def _collinear(Js, cn, live: list, free: list, diagnosis: dict) -> set:
    """The indices among `live` whose normalised sensitivity columns of Js
    (norms cn) are collinear (a singular value below 1e-3 of the largest);
    their diagnosis names the others of the group."""
    collinear = set()
    if len(live) > 1:
        A = Js[:, live] / cn[live]
        _, sv, vt = np.linalg.svd(A, full_matrices=False)
        for k, sval in enumerate(sv):
            if sval < 1e-3 * sv[0]:
                group = np.flatnonzero(np.abs(vt[k]) > 0.2)
                for jj in group:
                    i = live[jj]
                    collinear.add(i)
                    others = [free[live[o]] for o in group if live[o] != i]
                    diagnosis[free[i]] = "collinear at the optimum with " + (", ".join(others) or "others")
    return collinear


def identifiability(J, xs, x, r, free, held: dict) -> dict:
    """From the Jacobian J at the optimum x (residuals r): the undetermined
    parameters (held at the start, see _undetermined_at_start; or, among
    those fitted, ~zero or collinear at the optimum: they moved, and the
    report gives their value), the uncertainties of the others
    (s^2 (J^T J)^-1), strong correlations and weakly determined ones."""
    m, n = J.shape
    Js = J * xs  # relative sensitivities
    cn = np.linalg.norm(Js, axis=0)
    diagnosis = {free[i]: why for i, why in held.items()}
    fitted = [i for i in range(n) if i not in held]
    cmax = cn[fitted].max() if fitted else 0.0
    zero = {i for i in fitted if not (cn[i] > 1e-6 * max(cmax, 1e-300)) or cn[i] < 1e-9}
    for i in zero:
        diagnosis[free[i]] = "no sensitivity at the optimum"
    live = [i for i in fitted if i not in zero]
    collinear = _collinear(Js, cn, live, free, diagnosis)
    zero = sorted(set(held) | zero)
    undet = [free[i] for i in sorted(set(zero) | collinear)]
    det_idx = [i for i in range(n) if free[i] not in undet]
    s2 = float(np.sum(r ** 2)) / max(m - len(det_idx), 1)
    unc = {k: float("inf") for k in free}
    corr = {}
    if det_idx:
        Jd = J[:, det_idx]
        cov = np.linalg.pinv(Jd.T @ Jd) * s2
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
        for a, i in enumerate(det_idx):
            unc[free[i]] = float(sd[a])
        for a in range(len(det_idx)):
            for b in range(a + 1, len(det_idx)):
                if sd[a] > 0 and sd[b] > 0 and abs(cov[a, b] / (sd[a] * sd[b])) > 0.95:
                    corr[(free[det_idx[a]], free[det_idx[b]])] = float(cov[a, b] / (sd[a] * sd[b]))
    weak = []
    for i in det_idx:
        k = free[i]
        ref = abs(x[i]) if k not in ("phi_c_deg", "dphi_deg") else max(abs(x[i]), 1.0)
        partners = [b if a == k else a for (a, b), rr in corr.items() if k in (a, b) and abs(rr) > 0.99]
        if unc[k] > 0.25 * ref:
            weak.append(k)
            diagnosis[k] = f"weakly determined: std {unc[k]:.3g} > 25% of its value"
        elif partners:
            weak.append(k)
            diagnosis[k] = "weakly determined: correlation > 0.99 with " + ", ".join(partners)
    return {"determined": [free[i] for i in det_idx], "undetermined": undet, "weak": weak,
            "diagnosis": diagnosis, "uncertainty": unc, "correlation": corr,
            "held": [free[i] for i in sorted(held)]}
