"""The table of the relation's parameters, as the core holds it
(``_core.parameter_table()``, from parameters.hpp): names, units, Table 2
defaults, valid ranges, SI factors, the 3DEC plugin's property indices and
the calibration's default search boxes. The calibration, the exports and the
manual's parameter page read it from here; none keeps a copy."""
from __future__ import annotations

from . import _core

#: name -> row of ``_core.parameter_table()``, in the core's order
TABLE = {row["name"]: row for row in _core.parameter_table()}


def _range_text(row: dict) -> str:
    lo = "(" if row["lower_open"] else "["
    hi = ")" if row["upper_open"] else "]"
    up = "inf" if row["upper"] == float("inf") else f"{row['upper']:g}"
    return f"{lo}{row['lower']:g}, {up}{hi}"


def markdown() -> str:
    """The parameter table as a Markdown table (the manual's reference page).

    Returns
    -------
    str
        One row per parameter: plugin index, name, unit (any consistent
        system, and SI), Table 2 default (MPa, mm), the range accepted for the
        field alone, the SI factor and the meaning.

    Examples
    --------
    >>> markdown().splitlines()[2].split(" | ")[1]
    '`N_gamma0`'
    """
    rows = ["| # | name | unit | SI unit | default | valid range | SI factor | meaning |",
            "|---|---|---|---|---|---|---|---|"]
    for r in TABLE.values():
        rows.append(f"| {r['plugin_index']} | `{r['name']}` | {r['unit']} | {r['si_unit']} | {r['default']:.6g} | "
                    f"{_range_text(r)} | {r['si_factor']:g} | {r['meaning']} |")
    return "\n".join(rows)
