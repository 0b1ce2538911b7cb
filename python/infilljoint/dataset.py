"""One dataset of measured legs, the input of a calibration: each leg with
its kind, its normal stiffness K (CNS) and its weight, gathered once from
whatever the caller has (folders, files, arrays, (file, K) pairs) and
checked as a whole (no leg twice, lengths that are millimetres)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .data import KINDS, PathData, load_dataset, load_files, load_path
from .outputs import Refusal, require_input

#: the largest |gamma| or |u| of a whole dataset below this (mm) means the
#: lengths are metres: no direct-shear test moves less than 20 um in all its legs
MIN_LENGTH_MM = 0.02


@dataclass
class Dataset:
    """The legs of one calibration, each a PathData carrying its kind,
    `stiffness` (K, MPa/mm, CNS) and `weight` (default 1).

    Parameters
    ----------
    legs : list of PathData
        The legs, in the order given.
    notes : list of str
        Files seen but not used, with the reason (printed by the CLI).

    Examples
    --------
    >>> ds = Dataset.from_kinds(cnd=["cnd_5.csv"], cns=[("cns_5_K20.csv", 20.0)])  # doctest: +SKIP
    >>> ds.counts()  # doctest: +SKIP
    {'CTD': 0, 'CND': 1, 'CNL': 0, 'CNS': 1}
    """

    legs: list
    notes: list = field(default_factory=list)

    def __post_init__(self):
        self._check()

    # ------------------------------------------------------------ builders
    @classmethod
    def from_kinds(cls, cnd=(), ctd=(), cnl=(), cns=()) -> "Dataset":
        """The legs of the contract's keywords: lists of files, dicts of
        arrays, (n, 4) arrays or PathData per kind; `cns` items are
        ``(file_or_array, K)`` pairs (K in MPa/mm) or PathData with their K.

        Raises
        ------
        ValueError
            A leg that does not load (naming it), a CNS item without K.
        """
        legs = []
        for kind, given in (("CND", cnd), ("CTD", ctd), ("CNL", cnl), ("CNS", cns)):
            if given is None:
                continue
            pair = (kind == "CNS" and isinstance(given, tuple) and len(given) == 2
                    and isinstance(given[1], (int, float)) and not isinstance(given[1], bool))
            one = pair or isinstance(given, (str, Path, dict, PathData)) or (
                isinstance(given, np.ndarray) and given.ndim == 2)
            for i, item in enumerate([given] if one else given):
                it, K = item, None
                if kind == "CNS" and isinstance(it, tuple):
                    if len(it) != 2:
                        raise ValueError(f"cns[{i}]: must be (file_or_array, K), got a tuple of {len(it)}")
                    it, K = it
                elif kind == "CNS" and not isinstance(it, (PathData, dict)):
                    raise ValueError(f"cns[{i}]: a CNS leg needs its stiffness: give (file_or_array, K)")
                if isinstance(it, PathData) and it.kind == kind and K is None:
                    legs.append(it)
                    continue
                if isinstance(it, dict) and K is None:
                    K = it.get("stiffness", it.get("K"))
                    if kind == "CNS" and K is None:
                        raise ValueError(f"cns[{i}]: a CNS leg needs its stiffness: a \"K\" key or (arrays, K)")
                nm = str(it) if isinstance(it, (str, Path)) else getattr(it, "name", f"{kind.lower()}[{i}]")
                legs.append(load_path(it, kind, name=nm, stiffness=K))
        return cls(legs)

    @classmethod
    def from_inputs(cls, inputs) -> "Dataset":
        """The legs of folders (index.json or kinds in the file names) and
        CSV files as the CLI is given them; files not used go to `notes`.

        Raises
        ------
        Refusal
            A missing input, a bad index.json entry or leg, a leg given twice.
        """
        legs, notes, files = [], [], []
        for inp in inputs:
            if Path(inp).is_dir():
                legs += load_dataset(inp, notes=notes)
            else:
                files.append(require_input(inp, "input", folder=False))
        if files:
            legs += load_files(files)
        return cls(legs, notes)

    # ------------------------------------------------------------- queries
    def of_kind(self, kind: str) -> list:
        """The legs of one kind (CTD, CND, CNL or CNS)."""
        return [p for p in self.legs if p.kind == kind]

    def counts(self) -> dict:
        """Number of legs per kind."""
        return {k: len(self.of_kind(k)) for k in KINDS}

    def subset(self, legs) -> "Dataset":
        """Another dataset of some of these legs (same notes)."""
        return Dataset(list(legs), list(self.notes))

    def __len__(self):
        return len(self.legs)

    # -------------------------------------------------------------- checks
    def _check(self) -> None:
        """No file twice (it would count twice), unique names, and lengths
        in mm (a dataset whose every displacement stays below MIN_LENGTH_MM
        is in metres)."""
        seen = {}
        for p in self.legs:
            f = Path(p.name)
            key = str(f.resolve()) if f.suffix.lower() == ".csv" and f.exists() else None
            if key is not None:
                if key in seen:
                    raise Refusal(f"{p.name}: given twice (also as {seen[key]}): each leg counts once")
                seen[key] = p.name
        names = [p.name for p in self.legs]
        for i, p in enumerate(self.legs):
            if names.count(p.name) > 1:
                p.name = f"{p.name}#{i}"
        if self.legs:
            reach = max(float(np.max(np.abs(np.concatenate([p.gamma, p.u])))) for p in self.legs)
            if reach < MIN_LENGTH_MM:
                worst = max(self.legs, key=lambda p: float(np.max(np.abs(p.gamma))))
                raise Refusal(f"{worst.name}: gamma_mm, u_mm: the largest displacement of all legs is {reach:.3g}, "
                              f"below {MIN_LENGTH_MM} mm: these look like metres (the layout is in mm)")
