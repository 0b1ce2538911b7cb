"""The result of a calibration (`calibrate`): the fitted parameters, their
uncertainties, residuals and identifiability, with its JSON and report forms;
and the parameter groups a fit frees or holds (Table 2, the paper's
constants, the extensions)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from . import _core
from .identifiability import DETERMINED_BY
from .outputs import write_text

TABLE2 = dict(_core.Parameters().to_dict())
#: parameters fitted by default (Table 2 without sigma_ref: sigma_ref only
#: sets the unit in which N_u0 and N_uf are quoted, it is not identifiable)
DEFAULT_FREE = ("N_gamma0", "N_gamma_dil", "G_gamma0", "G_gammaf", "N_u0", "N_uf",
                "G_u_max_plus", "G_u_max_minus", "phi_deg", "phi_c_deg")
#: the paper's fixed constants, held unless freed
CONSTANTS = ("dilatancy_unload_ratio", "normal_unload_ratio", "stiffness_decay_base", "normal_exponent")
#: the extensions beyond the paper, freed by extended=True
EXTENSIONS = ("dphi_deg", "G_gamma0_exponent", "G_gammaf_exponent", "line_dilatancy", "dilatancy_slide",
              "stress_dilatancy", "dilatancy_below_line", "reversal_contraction", "reversal_stiffness_ratio")


@dataclass
class CalibrationResult:
    """The result of `calibrate`: fitted parameters, uncertainties, residuals
    and identifiability.

    Attributes
    ----------
    parameters : Parameters
        The fitted set.
    uncertainty : dict of str to float
        One standard deviation per free parameter (inf: undetermined).
    residuals, residuals_by_quantity : dict
        Per leg, the RMS of the normalised residuals (relation - data) /
        range: over both fitted quantities, and per quantity.
    determined, undetermined, weak, held : list of str
        Free parameters by what the legs tell of them.
    success : bool
        The optimiser converged.
    """

    parameters: "_core.Parameters"
    uncertainty: dict
    residuals: dict
    residuals_by_quantity: dict
    determined: list
    undetermined: list
    weak: list
    diagnosis: dict
    free: list
    start: dict
    bounds: dict
    extended: bool
    phi_m_cnl: dict
    paths: list
    success: bool
    message: str
    nfev: int
    cost: float
    correlation: dict = field(default_factory=dict)
    #: free parameters held at their start value (not determined at the start point)
    held: list = field(default_factory=list)
    #: one line per parameter that ended on a bound
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The result as plain data (what `to_json` writes; None for an inf uncertainty)."""
        return {
            "parameters": self.parameters.to_dict(),
            "uncertainty": {k: (v if math.isfinite(v) else None) for k, v in self.uncertainty.items()},
            "table2": {k: TABLE2[k] for k in self.parameters.to_dict()},
            "start": self.start,
            "free": self.free,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "determined": self.determined,
            "undetermined": self.undetermined,
            "held_at_start": self.held,
            "weak": self.weak,
            "warnings": self.warnings,
            "diagnosis": self.diagnosis,
            "extended": self.extended,
            "phi_m_max_cnl_deg": self.phi_m_cnl,
            "residuals": self.residuals,
            "residuals_by_quantity": self.residuals_by_quantity,
            "paths": self.paths,
            "success": self.success,
            "message": self.message,
            "nfev": self.nfev,
            "cost": self.cost,
        }

    def to_json(self, path) -> None:
        """Writes `to_dict` as JSON to the file `path` (atomically; replaces it)."""
        write_text(path, json.dumps(self.to_dict(), indent=2))

    def report(self) -> str:
        """The fit as text: the parameters beside Table 2, what is not determined and which test
        would determine it, bound warnings, the residuals per leg and the optimizer's verdict."""
        d = self.parameters.to_dict()
        lines = ["Calibration of the relation (least squares on the relation's responses)", ""]
        lines.append(f"{'parameter':24s} {'fitted':>10s} {'+/- 1 std':>10s} {'Table 2':>10s}  status")
        names = [k for k in d if self.extended or k not in EXTENSIONS]
        for k in names:
            v, t2 = d[k], TABLE2[k]
            if k in self.free:
                u = self.uncertainty.get(k, float("inf"))
                us = f"{u:10.3g}" if math.isfinite(u) else f"{'inf':>10s}"
                why = self.diagnosis.get(k, "")
                if k in self.held:
                    st = f"NOT DETERMINED ({why}); held at its start value"
                elif k in self.undetermined:
                    st = f"NOT DETERMINED ({why}); moved from its start {self.start[k]:.4g} to {v:.4g}"
                elif k in self.weak:
                    st = "fitted, " + why
                else:
                    st = "fitted"
            else:
                us, st = f"{'':10s}", "held"
            lines.append(f"{k:24s} {v:10.4g} {us} {t2:10.4g}  {st}")
        if self.phi_m_cnl:
            lines += ["", "max mobilised friction angle of the CNL/CNS shears (paper 3.3): " +
                      ", ".join(f"{Path(k).name} {v:.2f} deg" for k, v in self.phi_m_cnl.items())]
        lines += ["", "normalised RMS residual per path (relation - data)/range:"]
        for k, v in self.residuals.items():
            q = ", ".join(f"{a} {b:.4f}" if isinstance(b, float) else f"{a} {b}"
                          for a, b in self.residuals_by_quantity[k].items())
            lines.append(f"  {Path(k).name:40s} {v:.4f}   ({q})")
        if self.undetermined:
            lines += ["", "not determined by these legs; a test that would determine each:"]
            lines += [f"  {k:22s} {DETERMINED_BY.get(k, 'a leg that moves it')}" for k in self.undetermined]
        if self.correlation:
            lines += ["strongly correlated pairs (|r| > 0.95): " +
                      ", ".join(f"{a}/{b} {r:+.3f}" for (a, b), r in self.correlation.items())]
        if self.warnings:
            lines += [""] + [f"WARNING: {w}" for w in self.warnings]
        lines += ["", f"optimizer: {'converged' if self.success else 'NOT converged'} ({self.message}), "
                      f"{self.nfev} evaluations, cost {self.cost:.4g}"]
        return "\n".join(lines)
