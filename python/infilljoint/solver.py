"""Settings of the least-squares fits (the relation's calibration and the
Coulomb baseline): one place for the solver's limits, each with its reason."""
from __future__ import annotations

#: Relative step of the forward-difference Jacobian. The residuals are
#: replays integrated to a tolerance of about 1e-8, whose noise would swamp a
#: difference at scipy's default sqrt(eps) ~ 1.5e-8; 1e-4 keeps the
#: difference well above it and the truncation error small.
DIFF_STEP = 1e-4

#: Stopping tolerances (xtol, ftol, gtol) of least_squares: near the noise of
#: the replays, far below the uncertainty the fit reports.
FIT_TOL = 1e-8

#: Residual evaluations allowed per unknown (each Jacobian costs n + 1 of
#: them with forward differences): about 30 Jacobians, beyond which a fit that
#: has not converged is not converging.
JACOBIANS_PER_FIT = 30


def max_nfev(n_free: int) -> int:
    """Evaluation budget of a fit of `n_free` unknowns.

    Parameters
    ----------
    n_free : int
        Number of fitted unknowns.

    Returns
    -------
    int
        ``JACOBIANS_PER_FIT * (n_free + 1)``.

    Examples
    --------
    >>> max_nfev(10)
    330
    """
    return JACOBIANS_PER_FIT * (n_free + 1)
