"""Radial distribution feeders: IEEE 33- and 69-bus cases, a file format.

A :class:`Feeder` holds the network data the power flow needs, in physical units (ohm, kW,
kvar), indexed by bus number (Baran & Wu numbering, bus 1 = substation/slack). Loads follow
the project sign convention (``docs/glossary.md``): load positive.

- :func:`ieee33`, :func:`ieee69`: the Baran & Wu test feeders (their tables are feeder files
  in ``deploy/feeders``, sources cited in each file).
- :func:`synthetic_radial`: random radial feeders for scaling tests and benchmarks.
- :func:`load_feeder`, :func:`write_feeder`: the feeder file format (TOML or JSON, documented
  in ``docs/grid.md``, "Feeder file format"); every problem in a file is reported at once
  (:class:`FeederFileError`).
- :meth:`Feeder.validate`: every problem of a feeder's data (:mod:`pvcosim.grid.feeder_checks`).

Conversion from/to a pandapower network is :mod:`pvcosim.grid.pandapower_io`.

References
----------
.. [1] M. E. Baran and F. F. Wu, "Network reconfiguration in distribution systems for loss
   reduction and load balancing," IEEE Trans. Power Delivery, vol. 4, no. 2, pp. 1401-1407,
   1989.
.. [2] M. E. Baran and F. F. Wu, "Optimal capacitor placement on radial distribution
   systems," IEEE Trans. Power Delivery, vol. 4, no. 1, pp. 725-734, 1989.
.. [3] D. Das, "Optimal placement of capacitors in radial distribution system using a
   Fuzzy-GA method," Int. J. Electrical Power & Energy Systems 30(6-7), pp. 361-367, 2008.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pvcosim.grid.feeder_checks import feeder_problems
from pvcosim.resources import data_dir

__all__ = [
    "FEEDER_FORMAT",
    "Feeder",
    "FeederFileError",
    "feeder_from_dict",
    "ieee33",
    "ieee69",
    "load_feeder",
    "synthetic_radial",
    "write_feeder",
]


def _ro(a, dtype) -> np.ndarray:
    """Read-only 1-D copy of ``a``."""
    arr = np.array(a, dtype=dtype, copy=True).reshape(-1)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Feeder:
    """A radial distribution feeder.

    Parameters
    ----------
    name : str
        Case name.
    bus : ndarray of int
        Bus numbers, shape ``(n_bus,)``; the order every per-bus array follows.
    slack_bus : int
        Bus number of the substation (slack, reference angle).
    base_kv : float
        Line-to-line base voltage [kV].
    base_mva : float
        Three-phase power base [MVA] (only scales the per-unit system; results in physical
        units do not depend on it).
    from_bus, to_bus : ndarray of int
        Branch end bus numbers, shape ``(n_branch,)``.
    r_ohm, x_ohm : ndarray of float
        Branch series resistance and reactance [ohm] (positive sequence, per phase).
    p_kw, q_kvar : ndarray of float
        Standard (nominal) three-phase load of each bus [kW], [kvar], load positive, aligned to
        ``bus``; 0 at the slack.

    Notes
    -----
    Instances are immutable: the arrays are stored as read-only copies. Equality is identity.
    Call :meth:`validate` to get every problem in the data (the constructor does not check).
    """

    name: str
    bus: np.ndarray
    slack_bus: int
    base_kv: float
    base_mva: float
    from_bus: np.ndarray
    to_bus: np.ndarray
    r_ohm: np.ndarray
    x_ohm: np.ndarray
    p_kw: np.ndarray
    q_kvar: np.ndarray

    def __post_init__(self) -> None:
        for f in ("bus", "from_bus", "to_bus"):
            object.__setattr__(self, f, _ro(getattr(self, f), np.int64))
        for f in ("r_ohm", "x_ohm", "p_kw", "q_kvar"):
            object.__setattr__(self, f, _ro(getattr(self, f), np.float64))
        object.__setattr__(self, "slack_bus", int(self.slack_bus))
        object.__setattr__(self, "base_kv", float(self.base_kv))
        object.__setattr__(self, "base_mva", float(self.base_mva))

    # ------------------------------------------------------------------ properties
    @property
    def n_bus(self) -> int:
        """Number of buses."""
        return int(self.bus.size)

    @property
    def n_branch(self) -> int:
        """Number of branches."""
        return int(self.from_bus.size)

    @property
    def s_kva(self) -> np.ndarray:
        """Apparent power of each bus's standard load [kVA] = the bus's nominal capacity (the
        houses and the PV of a bus are scaled to it); 0 at a generation bus.

        For :func:`ieee33` the sum is 4548.5 kVA, the paper's "4.55 MVA nominal capacity".
        """
        return np.where(self.p_kw < 0.0, 0.0, np.hypot(self.p_kw, self.q_kvar))

    @property
    def load_buses(self) -> np.ndarray:
        """Bus numbers that carry a standard load (``s_kva > 0``), in ``bus`` order."""
        return self.bus[self.s_kva > 0.0]

    @property
    def generation_buses(self) -> np.ndarray:
        """Bus numbers whose standard load is negative (``p_kw < 0``): a generator's output
        (a pandapower static generator, say). A scenario must declare them
        (``grid.generation_buses``); the grid adds them to every step's loads
        (:meth:`fixed_loads`) and they carry no houses and no PV."""
        return self.bus[self.p_kw < 0.0]

    def fixed_loads(self) -> tuple[np.ndarray, np.ndarray]:
        """``(p_kw, q_kvar)`` that every step's power flow adds to the houses' loads: the
        standard load of each generation bus (negative: it injects), 0 elsewhere."""
        gen = self.p_kw < 0.0
        return np.where(gen, self.p_kw, 0.0), np.where(gen, self.q_kvar, 0.0)

    @property
    def z_base_ohm(self) -> float:
        """Impedance base ``base_kv**2 / base_mva`` [ohm]."""
        return self.base_kv**2 / self.base_mva

    @property
    def slack_index(self) -> int:
        """Position of the slack bus in ``bus``."""
        return int(self.index_of(self.slack_bus))

    def index_of(self, bus_numbers) -> np.ndarray | int:
        """Positions in ``bus`` of the given bus numbers (scalar in, scalar out).

        Raises
        ------
        KeyError
            If a bus number is not in the feeder.
        """
        b = np.asarray(bus_numbers, dtype=np.int64)
        order = np.argsort(self.bus, kind="stable")
        sorted_bus = self.bus[order]
        pos = np.searchsorted(sorted_bus, b)
        pos_c = np.clip(pos, 0, max(sorted_bus.size - 1, 0))
        bad = (sorted_bus.size == 0) | (sorted_bus[pos_c] != b)
        if np.any(bad):
            raise KeyError(f"bus(es) not in feeder {self.name!r}: {np.unique(b[bad]).tolist()}")
        idx = order[pos_c]
        return int(idx) if idx.ndim == 0 else idx

    def branch_index(self, from_bus: int, to_bus: int) -> int:
        """Position of the branch ``from_bus -> to_bus`` (orientation matters).

        Raises
        ------
        KeyError
            If no branch has exactly that orientation (the message says if the reverse exists).
        """
        hit = np.flatnonzero((self.from_bus == from_bus) & (self.to_bus == to_bus))
        if hit.size == 1:
            return int(hit[0])
        if hit.size > 1:
            raise KeyError(f"branch {from_bus}-{to_bus} appears {hit.size} times")
        rev = np.any((self.from_bus == to_bus) & (self.to_bus == from_bus))
        hint = f" (branch {to_bus}-{from_bus} exists: orientation matters)" if rev else ""
        raise KeyError(f"no branch {from_bus}-{to_bus} in feeder {self.name!r}{hint}")

    # ------------------------------------------------------------------ checks
    def validate(self) -> list[str]:
        """Every problem found in the data; an empty list means the feeder is usable.

        Checks array shapes, unique bus numbers, the slack, unknown buses and self-loops in
        branches, duplicate (parallel) branches, finite non-negative impedances that are not
        both zero and at most :data:`~pvcosim.grid.feeder_checks.R_X_MAX_OHM`, finite loads of
        at most :data:`~pvcosim.grid.feeder_checks.LOAD_MAX_KVA` (kW and kvar), zero load at
        the slack, positive bases, and that the branches form a tree spanning every bus
        (connected and radial: ``n_branch == n_bus - 1``);
        :func:`pvcosim.grid.feeder_checks.feeder_problems` makes the list.

        Examples
        --------
        >>> from pvcosim.grid.feeders import Feeder
        >>> bad = Feeder(name="bad", bus=[1, 2, 3], slack_bus=1, base_kv=12.66, base_mva=10.0,
        ...              from_bus=[1, 2], to_bus=[2, 2], r_ohm=[0.5, -0.5], x_ohm=[0.3, 0.3],
        ...              p_kw=[0.0, 500.0, 500.0], q_kvar=[0.0, 200.0, 200.0])
        >>> for problem in bad.validate():
        ...     print(problem)
        branch 1 (2-2): connects a bus to itself
        branch 1 (2-2): negative impedance (r=-0.5 ohm, x=0.3 ohm)
        not connected: buses unreachable from the slack: [3]
        """
        return feeder_problems(self)


# ---------------------------------------------------------------------- IEEE 33-bus
@functools.cache
def _read_built_in(name: str) -> Feeder:
    """The feeder file of a built-in feeder, shipped in the ``deploy`` folder (read once)."""
    return load_feeder(data_dir("deploy") / "feeders" / f"{name}.toml")


def _built_in(name: str, base_mva: float) -> Feeder:
    """A built-in feeder with the power base ``base_mva`` [MVA] (arrays are read-only, shared)."""
    feeder = _read_built_in(name)
    return feeder if base_mva == feeder.base_mva else dataclasses.replace(feeder, base_mva=base_mva)


def ieee33(base_mva: float = 10.0) -> Feeder:
    """The IEEE 33-bus radial feeder of Baran & Wu (1989) [1]_.

    12.66 kV, 33 buses, 32 lines (the 5 tie switches open and left out), standard load
    3715 kW + 2300 kvar (sum of apparent powers 4548.5 kVA); the table is
    ``deploy/feeders/ieee33.toml``. Line r and x in ohms exactly as
    published; they agree with ``pandapower.networks.case33bw()`` (checked in
    ``tests/test_powerflow.py``).

    Parameters
    ----------
    base_mva : float, optional
        Power base [MVA]; 10 MVA as in pandapower's case33bw. Results in kW/kvar and p.u.
        voltages do not depend on it.

    Returns
    -------
    Feeder
        With the substation at bus 1 (slack). At 1.0 p.u. the standard case gives a minimum of
        0.91309 p.u. at bus 18 and losses of 202.677 kW / 135.14 kvar.

    References
    ----------
    .. [1] M. E. Baran and F. F. Wu, "Network reconfiguration in distribution systems for loss
       reduction and load balancing," IEEE Trans. Power Delivery, vol. 4, no. 2,
       pp. 1401-1407, 1989.

    Examples
    --------
    >>> from pvcosim.grid.feeders import ieee33
    >>> f = ieee33()
    >>> f.n_bus, f.n_branch, float(f.p_kw.sum()), float(f.q_kvar.sum())
    (33, 32, 3715.0, 2300.0)
    >>> round(float(f.s_kva.sum()), 1)  # the paper's "4.55 MVA nominal capacity"
    4548.5
    """
    return _built_in("ieee33", base_mva)


def synthetic_radial(
    n_bus: int,
    seed: int = 0,
    *,
    base_kv: float = 12.66,
    base_mva: float = 10.0,
    total_p_kw: float = 3715.0,
    max_back: int = 8,
) -> Feeder:
    """A random radial feeder for scaling tests and benchmarks (not a physical design).

    Bus 1 is the slack; bus ``i >= 2`` hangs off a parent drawn uniformly from the
    ``max_back`` preceding buses, so the tree is long and branchy like a real feeder.
    Branch impedances are drawn around the IEEE 33-bus values and scaled down as ``n_bus``
    grows so that the total load ``total_p_kw`` (power factor about 0.9) gives a feasible,
    moderate voltage drop.

    Parameters
    ----------
    n_bus : int
        Number of buses (>= 2).
    seed : int, optional
        Seed of ``numpy.random.default_rng``.
    base_kv, base_mva : float, optional
        Bases [kV], [MVA].
    total_p_kw : float, optional
        Sum of the standard real loads [kW].
    max_back : int, optional
        How many preceding buses a new bus may attach to.
    """
    if n_bus < 2:
        raise ValueError(f"n_bus must be >= 2, got {n_bus}")
    rng = np.random.default_rng(seed)
    bus = np.arange(1, n_bus + 1)
    child = bus[1:]
    lo = np.maximum(1, child - max_back)
    parent = lo + (rng.random(child.size) * (child - lo)).astype(np.int64)
    parent = np.minimum(parent, child - 1)
    scale = 33.0 / n_bus
    r = rng.uniform(0.1, 1.0, child.size) * scale
    x = r * rng.uniform(0.5, 1.5, child.size)
    p = np.zeros(n_bus)
    p[1:] = rng.uniform(0.2, 1.8, n_bus - 1)
    p *= total_p_kw / p.sum()
    q = p * np.tan(np.arccos(0.9))
    return Feeder(
        name=f"synthetic_radial_{n_bus}_{seed}",
        bus=bus,
        slack_bus=1,
        base_kv=base_kv,
        base_mva=base_mva,
        from_bus=parent,
        to_bus=child,
        r_ohm=r,
        x_ohm=x,
        p_kw=p,
        q_kvar=q,
    )


# ---------------------------------------------------------------------- IEEE 69-bus
def ieee69(base_mva: float = 10.0) -> Feeder:
    """The 69-bus radial feeder of Baran & Wu (1989, capacitor placement) [1]_ [2]_.

    12.66 kV, 69 buses, 68 lines (the 5 tie lines open and left out), standard load
    3802.1 kW + 2694.7 kvar at 48 buses ("3.80 MW + 2.69 Mvar"). The data are MATPOWER's
    ``case69.m`` (version 2, r and x in ohm, loads in kW) [3]_, in ``deploy/feeders/ieee69.toml``.

    Parameters
    ----------
    base_mva : float, optional
        Power base [MVA]; 10 MVA as in MATPOWER. Results in kW/kvar and p.u. voltages do not
        depend on it.

    Returns
    -------
    Feeder
        Substation at bus 1 (slack). At 1.0 p.u. the standard case gives a minimum of
        0.90919 p.u. at bus 65 and losses of 224.99 kW / 102.16 kvar (published: 0.9092 p.u.,
        about 225 kW; checked in ``tests/test_feeders.py``).

    References
    ----------
    .. [1] M. E. Baran and F. F. Wu, "Optimal capacitor placement on radial distribution
       systems," IEEE Trans. Power Delivery, vol. 4, no. 1, pp. 725-734, 1989.
    .. [2] D. Das, "Optimal placement of capacitors in radial distribution system using a
       Fuzzy-GA method," Int. J. Electrical Power & Energy Systems 30(6-7), 2008.
    .. [3] R. D. Zimmerman, C. E. Murillo-Sanchez and R. J. Thomas, "MATPOWER," IEEE Trans.
       Power Systems 26(1), 2011; file ``data/case69.m`` (v2, 2020-09-30).
    """
    return _built_in("ieee69", base_mva)


# ---------------------------------------------------------------------- feeder files
FEEDER_FORMAT = "pvcosim-feeder/1"
"""Value of the ``format`` key of a feeder file (version 1)."""

_BUS_COLUMNS = ("bus", "p_kw", "q_kvar")
_BRANCH_COLUMNS = ("from_bus", "to_bus", "r_ohm", "x_ohm")
_TOP_KEYS = {"format", "name", "base_kv", "base_mva", "slack_bus", "source", "buses", "branches"}


class FeederFileError(ValueError):
    """A feeder file (or network) could not be turned into a valid :class:`Feeder`.

    Attributes
    ----------
    source : str
        The file path or a description of the input.
    problems : list of str
        Every problem found (not only the first).
    """

    def __init__(self, source: str, problems: list[str]):
        self.source = str(source)
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{self.source}: {len(self.problems)} problem(s):\n{lines}")


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _parse_table(doc: dict, key: str, columns: tuple, int_cols: set, problems: list) -> dict:
    """Columns of table ``key`` as lists (``None`` entries where a cell is bad)."""
    out = {c: [] for c in columns}
    tab = doc.get(key)
    if tab is None:
        problems.append(f"missing table [{key}]")
        return out
    if not isinstance(tab, dict):
        problems.append(f"[{key}] must be a table with 'columns' and 'rows'")
        return out
    for extra in sorted(set(tab) - {"columns", "rows"}):
        problems.append(f"[{key}]: unknown key {extra!r} (expected 'columns' and 'rows')")
    cols = tab.get("columns")
    rows = tab.get("rows")
    if not (isinstance(cols, list) and all(isinstance(c, str) for c in cols)):
        problems.append(f"[{key}].columns must be a list of column names {list(columns)}")
        cols = None
    elif sorted(cols) != sorted(columns) or len(set(cols)) != len(cols):
        missing = [c for c in columns if c not in cols]
        unknown = [c for c in cols if c not in columns]
        problems.append(
            f"[{key}].columns must be {list(columns)} in any order; "
            f"missing {missing}, unknown {unknown}"
        )
        cols = None
    if not isinstance(rows, list):
        problems.append(f"[{key}].rows must be a list of rows")
        return out
    if cols is None:
        return out
    for i, row in enumerate(rows, start=1):
        if not isinstance(row, list) or len(row) != len(cols):
            problems.append(f"[{key}] row {i}: expected {len(cols)} values {cols}, got {row!r}")
            for c in columns:
                out[c].append(None)
            continue
        for c, v in zip(cols, row, strict=True):
            if c in int_cols:
                ok = _is_int(v)
                kind = "an integer"
            else:
                ok = _is_num(v) and math.isfinite(v)
                kind = "a finite number"
            if not ok:
                problems.append(f"[{key}] row {i}: {c} must be {kind}, got {v!r}")
                v = None
            out[c].append(v)
    if not rows:
        problems.append(f"[{key}] has no rows")
    return out


def feeder_from_dict(doc: dict, source: str = "<dict>") -> Feeder:
    """Build a :class:`Feeder` from the parsed content of a feeder file (TOML or JSON).

    Parameters
    ----------
    doc : dict
        The document (see ``docs/grid.md``, "Feeder file format").
    source : str, optional
        Name used in error messages.

    Raises
    ------
    FeederFileError
        Listing every problem: structure, types, and :meth:`Feeder.validate`.
    """
    problems: list[str] = []
    if not isinstance(doc, dict):
        raise FeederFileError(source, ["the document must be a table/object at the top level"])
    fmt = doc.get("format")
    if fmt != FEEDER_FORMAT:
        problems.append(f"format must be {FEEDER_FORMAT!r}, got {fmt!r}")
    for extra in sorted(set(doc) - _TOP_KEYS):
        problems.append(f"unknown top-level key {extra!r}")
    name = doc.get("name", Path(source).stem)
    if not isinstance(name, str):
        problems.append(f"name must be a string, got {name!r}")
    for key in ("base_kv", "base_mva"):
        v = doc.get(key)
        if v is None:
            problems.append(f"missing {key}")
        elif not (_is_num(v) and math.isfinite(v) and v > 0):
            problems.append(f"{key} must be a positive number, got {v!r}")
    slack = doc.get("slack_bus")
    if slack is None:
        problems.append("missing slack_bus")
    elif not _is_int(slack):
        problems.append(f"slack_bus must be an integer, got {slack!r}")
    if "source" in doc and not isinstance(doc["source"], str):
        problems.append("source must be a string")
    buses = _parse_table(doc, "buses", _BUS_COLUMNS, {"bus"}, problems)
    branches = _parse_table(doc, "branches", _BRANCH_COLUMNS, {"from_bus", "to_bus"}, problems)
    if problems:  # the arrays are not trustworthy: report what we have
        raise FeederFileError(source, problems)
    feeder = Feeder(
        name=name,
        bus=buses["bus"],
        slack_bus=slack,
        base_kv=doc["base_kv"],
        base_mva=doc["base_mva"],
        from_bus=branches["from_bus"],
        to_bus=branches["to_bus"],
        r_ohm=branches["r_ohm"],
        x_ohm=branches["x_ohm"],
        p_kw=buses["p_kw"],
        q_kvar=buses["q_kvar"],
    )
    problems = feeder.validate()
    if problems:
        raise FeederFileError(source, problems)
    return feeder


def load_feeder(path) -> Feeder:
    """Read a feeder file (``.toml`` or ``.json``, format ``pvcosim-feeder/1``).

    Parameters
    ----------
    path : str or os.PathLike
        The file. The suffix selects the parser: ``.json`` for JSON, anything else TOML.

    Returns
    -------
    Feeder
        Validated (:meth:`Feeder.validate` is empty).

    Raises
    ------
    FeederFileError
        With every problem found (syntax error, missing/unknown keys, bad columns or cells,
        and every :meth:`Feeder.validate` finding), one per line.
    FileNotFoundError
        If the file does not exist.
    UnicodeDecodeError
        If it is not UTF-8 text.

    Notes
    -----
    Format (``docs/grid.md``)::

        format = "pvcosim-feeder/1"
        name = "ieee69"            # optional, default: the file stem
        source = "..."             # optional free text (provenance)
        base_kv = 12.66            # line-to-line [kV]
        base_mva = 10.0            # [MVA]
        slack_bus = 1

        [buses]                    # every bus, with its standard load (load positive)
        columns = ["bus", "p_kw", "q_kvar"]
        rows = [[1, 0.0, 0.0], [2, 100.0, 60.0]]

        [branches]                 # series impedance per phase [ohm], no shunt
        columns = ["from_bus", "to_bus", "r_ohm", "x_ohm"]
        rows = [[1, 2, 0.0922, 0.047]]

    The JSON form is the same document as an object.
    """
    from pvcosim.userfiles import FEEDER_LIMIT_BYTES, UserFileError, read_bytes

    path = Path(path)
    try:
        text = read_bytes(path, FEEDER_LIMIT_BYTES, "a feeder file").decode("utf-8")
    except UserFileError as exc:
        raise FeederFileError(str(path), [str(exc)]) from None
    try:
        doc = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise FeederFileError(str(path), [f"syntax error: {exc}"]) from exc
    return feeder_from_dict(doc, str(path))


def _num(v: float) -> str:
    """Shortest round-tripping text of a number (TOML and JSON)."""
    v = float(v)
    return str(int(v)) + ".0" if v.is_integer() and abs(v) < 1e15 else repr(v)


def write_feeder(feeder: Feeder, path, *, source: str | None = None) -> Path:
    """Write a feeder file that :func:`load_feeder` reads back to the same data.

    Parameters
    ----------
    feeder : Feeder
        Must be valid (:meth:`Feeder.validate` empty).
    path : str or os.PathLike
        ``.json`` writes JSON, anything else TOML. Floats are written with ``repr`` (shortest
        round-trip text), so the round trip is exact.
    source : str, optional
        Provenance text stored in the ``source`` key.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FeederFileError
        If the feeder is not valid.
    """
    problems = feeder.validate()
    if problems:
        raise FeederFileError(f"feeder {feeder.name!r}", problems)
    path = Path(path)
    bus_rows = [
        f"[{b}, {_num(p)}, {_num(q)}]"
        for b, p, q in zip(feeder.bus.tolist(), feeder.p_kw, feeder.q_kvar, strict=True)
    ]
    br_rows = [
        f"[{f}, {t}, {_num(r)}, {_num(x)}]"
        for f, t, r, x in zip(
            feeder.from_bus.tolist(),
            feeder.to_bus.tolist(),
            feeder.r_ohm,
            feeder.x_ohm,
            strict=True,
        )
    ]
    if path.suffix.lower() == ".json":
        doc = {
            "format": FEEDER_FORMAT,
            "name": feeder.name,
            **({"source": source} if source is not None else {}),
            "base_kv": feeder.base_kv,
            "base_mva": feeder.base_mva,
            "slack_bus": feeder.slack_bus,
        }
        head = json.dumps(doc, indent=1)[:-2]
        text = (
            head
            + ',\n "buses": {\n  "columns": ["bus", "p_kw", "q_kvar"],\n  "rows": [\n   '
            + ",\n   ".join(bus_rows)
            + '\n  ]\n },\n "branches": {\n'
            + '  "columns": ["from_bus", "to_bus", "r_ohm", "x_ohm"],\n  "rows": [\n   '
            + ",\n   ".join(br_rows)
            + "\n  ]\n }\n}\n"
        )
    else:
        lines = [
            f"# pvcosim feeder file ({FEEDER_FORMAT}), see docs/grid.md",
            f'format = "{FEEDER_FORMAT}"',
            f"name = {json.dumps(feeder.name)}",
        ]
        if source is not None:
            lines.append(f"source = {json.dumps(source)}")
        lines += [
            f"base_kv = {_num(feeder.base_kv)}",
            f"base_mva = {_num(feeder.base_mva)}",
            f"slack_bus = {feeder.slack_bus}",
            "",
            "[buses]",
            'columns = ["bus", "p_kw", "q_kvar"]',
            "rows = [",
            *(f"  {r}," for r in bus_rows),
            "]",
            "",
            "[branches]",
            'columns = ["from_bus", "to_bus", "r_ohm", "x_ohm"]',
            "rows = [",
            *(f"  {r}," for r in br_rows),
            "]",
            "",
        ]
        text = "\n".join(lines)
    path.write_text(text, encoding="utf-8")
    return path


BUILT_IN = {"ieee33": ieee33, "ieee69": ieee69}


def get_feeder(spec: str, base_dir: str | Path = ".") -> Feeder:
    """The scenario's feeder: a built-in name (``ieee33``, ``ieee69``) or a feeder file.

    Parameters
    ----------
    spec : str
        ``grid.feeder`` of the scenario.
    base_dir : str or Path
        Folder that a relative file path is resolved against (the scenario's folder).
    """
    if spec in BUILT_IN:
        return BUILT_IN[spec]()
    path = Path(spec)
    if not path.is_absolute():
        path = Path(base_dir) / path
    return load_feeder(path)
