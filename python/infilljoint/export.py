"""A calibration turned into host input: the 3DEC data-file commands of the
joint-model plugin (`plugins/itasca`, model name `infilljoint`) and a JSON
record for other hosts. Values are `Parameters.si()` (Pa, m, degrees);
names and units are the core's own table (`paramtable`, the one table the
C ABI and the plugin use), plus the
plugin's `tolerance`."""
from __future__ import annotations

import json

from . import _core
from .paramtable import TABLE

#: SI unit of each unit kind of the core's table (paramtable)
SI_UNITS = {row["unit"]: row["si_unit"] for row in TABLE.values()}
MODEL_NAME = "infilljoint"
DEFAULT_TOLERANCE = 1e-8  # the plugin's default integration tolerance


def unit_of(name: str) -> str:
    """The core's unit kind of a parameter (``stress/length``, ``stress``, ``length``, ``deg``, ``-``).

    Examples
    --------
    >>> unit_of("N_u0")
    'stress/length'
    """
    return TABLE[name]["unit"]


def meaning_of(name: str) -> str:
    """The core's one-line meaning of a parameter."""
    return TABLE[name]["meaning"]


def si_values(parameters) -> dict:
    """name -> value in SI (Pa, m, degrees), in the core's order (`Parameters.names`).

    Examples
    --------
    >>> si_values(_core.Parameters())["sigma_ref"]
    1000000.0
    """
    si = parameters.si().to_dict()
    return {k: float(si[k]) for k in _core.Parameters.names}


def to_3dec(parameters, tolerance: float = DEFAULT_TOLERANCE, source: str = "") -> str:
    """The lines of a 3DEC 7 data file that give the plugin these parameters.

    Parameters
    ----------
    parameters : Parameters
        In MPa and mm (as fitted); written in SI.
    tolerance : float
        The plugin's integration tolerance property.
    source : str
        Where the values come from (a comment line).

    Returns
    -------
    str
        ``block contact jmodel assign infilljoint`` and one ``block contact
        property NAME VALUE range jmodel 'infilljoint'`` line per property,
        units in comments (``;``).

    Examples
    --------
    >>> print(to_3dec(_core.Parameters()).splitlines()[3])  # doctest: +SKIP
    block contact jmodel assign infilljoint
    """
    if not (0.0 < tolerance < 1.0):
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance}")
    vals = si_values(parameters)
    w = max(len(k) for k in vals)
    lines = [f"; joint model '{MODEL_NAME}' (plugin jmodel{MODEL_NAME}), properties in SI: Pa, m, degrees",
             f"; from {source}" if source else "; from an infilljoint calibration",
             "; subcontacts first: block contact generate-subcontacts (rigid) or block zone generate (deformable)",
             f"block contact jmodel assign {MODEL_NAME}"]
    for k, v in vals.items():
        unit = SI_UNITS.get(unit_of(k), unit_of(k))
        lines.append(f"block contact property {k:<{w}s} {v:.10g} range jmodel '{MODEL_NAME}'   "
                     f"; {unit}: {meaning_of(k)}")
    lines.append(f"block contact property {'tolerance':<{w}s} {tolerance:.10g} range jmodel '{MODEL_NAME}'   "
                 "; -: integration tolerance of each step")
    return "\n".join(lines) + "\n"


def to_json(parameters, tolerance: float = DEFAULT_TOLERANCE, source: str = "") -> str:
    """The same properties for other hosts, in SI.

    Parameters
    ----------
    parameters : Parameters
        In MPa and mm (as fitted).
    tolerance : float
        The plugin's integration tolerance property.
    source : str
        Where the values come from.

    Returns
    -------
    str
        JSON ``{"model", "source", "units", "properties": {name: value},
        "property_units": {name: unit}}``.

    Examples
    --------
    >>> json.loads(to_json(_core.Parameters()))["properties"]["N_u0"]
    20000000000.0
    """
    vals = si_values(parameters)
    return json.dumps({"model": MODEL_NAME, "source": source, "units": "SI (Pa, m, degrees)",
                       "properties": dict(vals, tolerance=tolerance),
                       "property_units": dict({k: SI_UNITS.get(unit_of(k), unit_of(k)) for k in vals},
                                              tolerance="-")}, indent=2) + "\n"
