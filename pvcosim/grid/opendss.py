"""Three-phase unbalanced feeders through OpenDSS, the reference engine of the field.

A feeder given as an OpenDSS script (the IEEE 13-, 34- and 123-node test feeders shipped in
``deploy/feeders/opendss``, or a user's ``Master.dss``) is compiled once into a
:class:`DssNetwork`: its buses and their phases, its spot loads, regulators and capacitors,
and a positive-sequence :class:`~pvcosim.grid.feeders.Feeder` of the same buses (what the
placement of the houses, the PV nameplates, the controller's feeder view and the LinDistFlow
surrogate take). :class:`OpenDssEngine` then solves the unbalanced network every step with the
houses' and the PV's power on the phases they sit on, the regulators' taps set by pvcosim's
rule (OpenDSS's own controls are off), and returns the voltage of every phase.

OpenDSS runs in-process through DSS-Extensions' ``dss-python`` (a separate engine context per
model, so two models in one process do not share a circuit).

References
----------
.. [1] R. C. Dugan and T. E. McDermott, "An open source platform for collaborating on smart
   grid research," IEEE PES General Meeting, 2011 (OpenDSS).
.. [2] W. H. Kersting, "Radial distribution test feeders," IEEE PES Winter Meeting, 2001 (the
   IEEE 13-, 34- and 123-node feeders); Distribution System Modeling and Analysis, 4th ed.,
   CRC Press, 2017, ch. 7 (the step-voltage regulator and its line drop compensator).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pvcosim.grid.feeders import Feeder
from pvcosim.resources import data_dir

__all__ = [
    "PHASES",
    "SHIPPED",
    "DssCapacitor",
    "DssLoad",
    "DssNetwork",
    "DssRegulator",
    "OpenDssEngine",
    "OpenDssError",
    "dss_script_of",
    "feeder_script",
    "read_network",
]

#: The phase names of the bus table's columns, OpenDSS nodes 1, 2, 3.
PHASES = ("a", "b", "c")

#: The shipped OpenDSS feeders: name -> script in ``deploy/feeders/opendss``.
SHIPPED = {
    "ieee13": "13Bus/IEEE13Nodeckt.dss",
    "ieee34": "34Bus/ieee34Mod1.dss",
    "ieee123": "123Bus/IEEE123Master.dss",
}

#: First id given to a bus whose OpenDSS name is not a whole number (``150r`` of the 123-node
#: feeder): such buses are numbered from here in the order OpenDSS lists them.
NAMED_BUS_ID0 = 1001

#: A regulator's tap step [p.u. of ratio]: 32 steps over +-10 % (OpenDSS's default, and the
#: paper's SVR, :func:`pvcosim.grid.svr.svr_ratio`).
TAP_STEP = 0.00625

#: The voltage range [p.u.] in which OpenDSS keeps a load at constant power (outside, it
#: turns it into a constant impedance). Set wide, so that the houses and the PV are constant
#: power as they are in pvcosim's Newton-Raphson.
LOAD_V_RANGE_PU = (0.5, 1.5)


class OpenDssError(RuntimeError):
    """OpenDSS refused a script or a solve did not converge; the message says which."""


def dss_script_of(spec: str, base_dir: str | Path = ".") -> Path | None:
    """The OpenDSS script of a ``grid.feeder`` value, None where it is not one.

    Parameters
    ----------
    spec : str
        A shipped name (:data:`SHIPPED`) or a path ending in ``.dss`` (any case).
    base_dir : str or Path
        Folder a relative path is taken against (the scenario's folder).
    """
    if spec in SHIPPED:
        return data_dir("deploy") / "feeders" / "opendss" / SHIPPED[spec]
    if str(spec).lower().endswith(".dss"):
        path = Path(spec)
        return path if path.is_absolute() else Path(base_dir) / path
    return None


@dataclass(frozen=True)
class DssLoad:
    """A spot load of the script: its name, bus index, nodes (1..3) and nominal power."""

    name: str
    bus_index: int
    nodes: tuple[int, ...]
    p_kw: float
    q_kvar: float
    delta: bool


@dataclass(frozen=True)
class DssRegulator:
    """A regulator control of the script and the transformer it steps.

    Attributes
    ----------
    name : str
        The RegControl's name.
    transformer : str
        The transformer whose winding ``winding`` it taps.
    bus_index : int
        Index of the regulated bus (the winding's bus).
    from_index : int
        Index of the bus of the transformer's other winding (the branch's from-bus).
    phase : int
        The node (1..3) its potential transformer measures.
    vreg_v, band_v : float
        Set point and band width [V on the 120-V base of ``ptratio``].
    ptratio, ctprim : float
        Potential transformer ratio, CT primary rating [A].
    r_v, x_v : float
        Line drop compensator setting [V].
    """

    name: str
    transformer: str
    winding: int
    bus_index: int
    from_index: int
    phase: int
    vreg_v: float
    band_v: float
    ptratio: float
    ctprim: float
    r_v: float
    x_v: float

    @property
    def setpoint_pu(self) -> float:
        """Set point as a share of the 120-V base [p.u.]."""
        return self.vreg_v / 120.0

    @property
    def deadband_pu(self) -> float:
        """Half the band [p.u. of the 120-V base]: the rule's deadband."""
        return self.band_v / 240.0


@dataclass(frozen=True)
class DssCapacitor:
    """A capacitor bank of the script: name, bus index, nodes, rating [kvar] and whether the
    script leaves it on."""

    name: str
    bus_index: int
    nodes: tuple[int, ...]
    kvar: float
    on: bool = True


@dataclass(frozen=True, eq=False)
class DssNetwork:
    """A compiled OpenDSS feeder, as pvcosim takes it.

    Attributes
    ----------
    name : str
        The circuit's name.
    script : Path
        The script it was compiled from.
    bus_names : tuple of str
        OpenDSS bus names, in OpenDSS's order (every per-bus array follows it).
    bus : numpy.ndarray of int
        pvcosim's bus ids: the name where it is a whole number, else
        :data:`NAMED_BUS_ID0` upward.
    phases : numpy.ndarray of bool, shape (n_bus, 3)
        Nodes 1, 2, 3 present at each bus.
    kv_ln : numpy.ndarray
        Line-to-neutral base voltage of each bus [kV].
    loads, regulators, capacitors : tuple
        The script's spot loads, regulator controls and capacitors.
    feeder : Feeder
        The positive-sequence feeder of the same buses (:func:`_positive_sequence`).
    """

    name: str
    script: Path
    bus_names: tuple[str, ...]
    bus: np.ndarray
    phases: np.ndarray
    kv_ln: np.ndarray
    loads: tuple[DssLoad, ...]
    regulators: tuple[DssRegulator, ...]
    capacitors: tuple[DssCapacitor, ...]
    feeder: Feeder

    @property
    def n_bus(self) -> int:
        return len(self.bus_names)

    def node_loads(self) -> tuple[np.ndarray, np.ndarray]:
        """The spot loads per bus and phase ``(p_kw, q_kvar)``, shape (n_bus, 3); a load on
        several nodes (three-phase, or delta) is shared equally among them."""
        p = np.zeros((self.n_bus, 3))
        q = np.zeros((self.n_bus, 3))
        for ld in self.loads:
            cols = [n - 1 for n in ld.nodes]
            p[ld.bus_index, cols] += ld.p_kw / len(cols)
            q[ld.bus_index, cols] += ld.q_kvar / len(cols)
        return p, q

    def capacitor_kvar(self) -> np.ndarray:
        """The capacitor banks' rating per bus [kvar], all phases, at nominal voltage."""
        q = np.zeros(self.n_bus)
        for cap in self.capacitors:
            q[cap.bus_index] += cap.kvar
        return q

    def bus_of(self, name: str) -> int:
        """pvcosim's id of an OpenDSS bus name (any case)."""
        try:
            return int(self.bus[self.bus_names.index(name.lower())])
        except ValueError:
            raise KeyError(f"no bus {name!r} in OpenDSS feeder {self.name!r}") from None


def _context():
    """A new OpenDSS engine context (dss-python), errors raised as Python exceptions."""
    from dss import DSS  # imported where a feeder is compiled: 0.1 s, and only these need it

    ctx = DSS.NewContext()
    ctx.AllowChangeDir = False  # a script's Compile must not move this process's folder
    return ctx


def _compile(ctx, script: Path) -> None:
    script = Path(script)
    if not script.is_file():
        raise OpenDssError(f"OpenDSS script {script} not found")
    try:
        ctx.Text.Command = "Clear"
        ctx.Text.Command = f'Redirect "{script.resolve()}"'
    except Exception as exc:  # dss-python raises DSSException (a plain Exception subclass)
        raise OpenDssError(f"OpenDSS could not compile {script}: {exc}") from None
    if ctx.ActiveCircuit is None or ctx.ActiveCircuit.NumBuses == 0:
        raise OpenDssError(f"{script} defines no circuit")


def _bus_ids(names: list[str]) -> np.ndarray:
    ids, seen, nxt = [], set(), NAMED_BUS_ID0
    numeric = {int(n) for n in names if n.isdigit()}
    for n in names:
        if n.isdigit() and int(n) not in seen:
            ids.append(int(n))
        else:
            while nxt in numeric or nxt in seen:
                nxt += 1
            ids.append(nxt)
        seen.add(ids[-1])
    return np.array(ids, dtype=np.int64)


def _nodes_of(bus_spec: str, n_phases: int) -> tuple[str, tuple[int, ...]]:
    """``"650.1.2"`` -> ``("650", (1, 2))``; no nodes given: 1..n_phases."""
    name, *nodes = bus_spec.lower().split(".")
    got = tuple(int(n) for n in nodes if n not in ("0", "")) or tuple(range(1, n_phases + 1))
    return name, got[:n_phases] if len(got) > n_phases else got


def _each(collection):
    """Iterate an OpenDSS collection, leaving each element active in turn."""
    i = collection.First
    while i:
        yield
        i = collection.Next


def read_network(script: str | Path) -> DssNetwork:
    """Compile an OpenDSS script and read what pvcosim needs of it (:class:`DssNetwork`).

    Raises
    ------
    OpenDssError
        The script is missing, does not compile, or has no circuit.
    """
    path = Path(script).resolve()
    # compiled once a process, again when the script changes (a notebook's edit)
    return _read_network(path, path.stat().st_mtime_ns if path.is_file() else 0)


@functools.cache
def _read_network(script: Path, mtime_ns: int) -> DssNetwork:
    ctx = _context()
    _compile(ctx, script)
    c = ctx.ActiveCircuit
    names = [n.lower() for n in c.AllBusNames]
    index = {n: i for i, n in enumerate(names)}
    phases = np.zeros((len(names), 3), dtype=bool)
    kv_ln = np.zeros(len(names))
    for i, n in enumerate(names):
        c.SetActiveBus(n)
        for node in c.ActiveBus.Nodes:
            if 1 <= node <= 3:
                phases[i, node - 1] = True
        kv_ln[i] = c.ActiveBus.kVBase
    loads = []
    for _ in _each(c.Loads):
        el = c.ActiveCktElement
        bus, nodes = _nodes_of(el.BusNames[0], el.NumPhases)
        loads.append(
            DssLoad(c.Loads.Name, index[bus], nodes, c.Loads.kW, c.Loads.kvar, c.Loads.IsDelta)
        )
    regs = []
    for _ in _each(c.RegControls):
        r = c.RegControls
        regs.append([r.Name, r.Transformer.lower(), r.Winding, r.ForwardVreg, r.ForwardBand,
                     r.PTratio, r.CTPrimary, r.ForwardR, r.ForwardX])  # fmt: skip
    regulators = []
    for name, tr, wdg, vreg, band, pt, ct, r_v, x_v in regs:
        c.SetActiveElement(f"Transformer.{tr}")
        ends = c.ActiveCktElement.BusNames
        bus, nodes = _nodes_of(ends[wdg - 1], 3)
        other = index[_nodes_of(ends[2 - wdg], 3)[0]]
        # the PT measures the first phase of a ganged (three-phase) regulator
        regulators.append(
            DssRegulator(name, tr, wdg, index[bus], other, nodes[0], vreg, band, pt, ct, r_v,
                         x_v)
        )  # fmt: skip
    caps = []
    for _ in _each(c.Capacitors):
        el = c.ActiveCktElement
        bus, nodes = _nodes_of(el.BusNames[0], el.NumPhases)
        on = any(int(x) for x in c.Capacitors.States)
        caps.append(DssCapacitor(c.Capacitors.Name, index[bus], nodes, c.Capacitors.kvar, on))
    ids = _bus_ids(names)
    feeder = _positive_sequence(ctx, c.Name, names, ids, kv_ln, loads)
    return DssNetwork(c.Name, script, tuple(names), ids, phases, kv_ln, tuple(loads),
                      tuple(regulators), tuple(caps), feeder)  # fmt: skip


def _z1_ohm(z: np.ndarray) -> complex:
    """Positive-sequence impedance of an n-phase series impedance matrix [ohm]: the self
    impedance less the mutual (the mean of each), the self impedance of one phase."""
    n = z.shape[0]
    if n == 1:
        return complex(z[0, 0])
    off = (z.sum() - np.trace(z)) / (n * n - n)
    return complex(np.trace(z) / n - off)


def _positive_sequence(ctx, name, names, ids, kv_ln, loads) -> Feeder:
    """The positive-sequence feeder of a compiled circuit.

    Every line (switches included) is a branch of its positive-sequence impedance
    (:func:`_z1_ohm` of its impedance matrix times its length), every two-winding
    transformer a branch of its short-circuit impedance; impedances are referred to the
    source's voltage level; the single-phase units of a bank between the same two buses are
    one branch of one unit's impedance. A bus's standard load is the sum of its spot loads (all
    phases), so that the houses and the PV are scaled to the script's loading.
    """
    c = ctx.ActiveCircuit
    index = {n: i for i, n in enumerate(names)}
    c.Vsources.First  # noqa: B018 (makes the first source the active element)
    slack = _nodes_of(c.ActiveCktElement.BusNames[0], 3)[0]
    kv_ref = kv_ln[index[slack]]
    f, t, r, x = [], [], [], []
    seen: set[frozenset] = set()

    def add(b1: str, b2: str, z_ohm: complex, kv_side: float) -> None:
        pair = frozenset((b1, b2))
        if pair in seen:  # the single-phase units of a bank: one branch of a unit's impedance
            return
        seen.add(pair)
        refer = (kv_ref / kv_side) ** 2 if kv_side > 0 else 1.0
        f.append(ids[index[b1]])
        t.append(ids[index[b2]])
        r.append(max(z_ohm.real * refer, 0.0))
        x.append(max(z_ohm.imag * refer, 1e-9))

    for _ in _each(c.Lines):
        ln = c.Lines
        n = ln.Phases
        z = (np.reshape(ln.Rmatrix, (n, n)) + 1j * np.reshape(ln.Xmatrix, (n, n))) * ln.Length
        b1, b2 = _nodes_of(ln.Bus1, n)[0], _nodes_of(ln.Bus2, n)[0]
        add(b1, b2, _z1_ohm(z), kv_ln[index[b1]])
    for _ in _each(c.Transformers):
        tr = c.Transformers
        buses = [_nodes_of(b, 3)[0] for b in c.ActiveCktElement.BusNames]
        n_ph = c.ActiveCktElement.NumPhases
        tr.Wdg = 1
        kv, kva, r_pct = tr.kV, tr.kVA, tr.R
        tr.Wdg = 2
        r_pct += tr.R
        kv_phase = kv / math.sqrt(3) if n_ph > 1 else kv
        z_base = kv_phase**2 / (kva / n_ph / 1e3)
        z = complex(r_pct / 100.0, tr.Xhl / 100.0) * z_base
        add(buses[0], buses[1], z, kv_phase)
    p = np.zeros(len(names))
    q = np.zeros(len(names))
    for ld in loads:
        p[ld.bus_index] += ld.p_kw
        q[ld.bus_index] += ld.q_kvar
    return Feeder(name=name, bus=ids, slack_bus=int(ids[index[slack]]),
                  base_kv=kv_ref * math.sqrt(3), base_mva=10.0, from_bus=f, to_bus=t,
                  r_ohm=r, x_ohm=x, p_kw=p, q_kvar=q)  # fmt: skip


def feeder_script(feeder: Feeder, v_slack_pu: float = 1.0) -> str:
    """An OpenDSS script of a pvcosim feeder, balanced three-phase.

    Each branch a three-phase line of the branch's impedance on every phase and no mutual
    coupling (``r1 = r0``, ``x1 = x0``, no capacitance), the slack a stiff source at
    ``v_slack_pu``; no loads (:class:`OpenDssEngine` adds them). With its loads shared
    equally among the phases, OpenDSS solves the same positive-sequence network as
    :class:`pvcosim.grid.powerflow.PowerFlowModel`.
    """
    lines = [
        "Clear",
        f"New Circuit.{feeder.name} basekv={feeder.base_kv!r} pu={v_slack_pu!r} phases=3 "
        f"bus1={feeder.slack_bus} MVAsc3=1e9 MVAsc1=1e9",
    ]
    for k in range(feeder.n_branch):
        r, x = float(feeder.r_ohm[k]), float(feeder.x_ohm[k])
        lines.append(
            f"New Line.b{k} phases=3 bus1={feeder.from_bus[k]} bus2={feeder.to_bus[k]} "
            f"r1={r!r} x1={x!r} r0={r!r} x0={x!r} c1=0 c0=0 length=1 units=none"
        )
    lines += [f"Set VoltageBases=[{feeder.base_kv!r}]", "CalcVoltageBases"]
    return "\n".join(lines)


class OpenDssEngine:
    """A feeder in OpenDSS, prepared for a solve every step.

    Parameters
    ----------
    network : DssNetwork or Feeder
        A compiled OpenDSS script, or a pvcosim feeder (solved as :func:`feeder_script`).
    spot_load_scale : float, default 0.0
        What stays of the script's own spot loads (0: the houses replace them; 1: kept as
        the script has them).
    tolerance : float, default 1e-10
        OpenDSS's convergence tolerance on the node voltages [p.u.].
    max_iterations : int, default 100

    Notes
    -----
    Every node (bus and phase) gets one constant-power load whose kW and kvar the step sets
    (:meth:`solve`): the houses' load less the PV's output on that phase, load positive.
    OpenDSS's regulator and capacitor controls are off (``Set ControlMode=OFF``); the
    regulators' taps are set with :meth:`set_tap`.
    """

    def __init__(
        self,
        network: DssNetwork | Feeder,
        *,
        load_nodes: np.ndarray | None = None,
        spot_load_scale: float = 0.0,
        tolerance: float = 1e-10,
        max_iterations: int = 100,
    ):
        self.ctx = _context()
        if isinstance(network, Feeder):
            feeder = network
            self.network = None
            for line in feeder_script(feeder).splitlines():
                self.ctx.Text.Command = line
            names = [str(b) for b in feeder.bus]
            present = np.ones((feeder.n_bus, 3), dtype=bool)
            kv_ln = np.full(feeder.n_bus, feeder.base_kv / math.sqrt(3))
            self.regulators: tuple[DssRegulator, ...] = ()
            self.capacitors: tuple[DssCapacitor, ...] = ()
            default_nodes = present & (feeder.s_kva > 0)[:, None]
        else:
            feeder = network.feeder
            self.network = network
            _compile(self.ctx, network.script)
            names, present, kv_ln = list(network.bus_names), network.phases, network.kv_ln
            self.regulators = network.regulators
            self.capacitors = network.capacitors
            p, q = network.node_loads()
            default_nodes = (p != 0) | (q != 0)
        self.bus = feeder.bus
        self.circuit = self.ctx.ActiveCircuit
        self.text = self.ctx.Text
        if spot_load_scale != 1.0:
            self._scale_spot_loads(spot_load_scale)
        self.text.Command = "Set ControlMode=OFF"
        self.text.Command = f"Set Tolerance={tolerance!r} MaxIterations={int(max_iterations)}"
        self.names = names
        self.present = present
        self.kv_ln = np.asarray(kv_ln, dtype=float)
        nodes = default_nodes if load_nodes is None else np.asarray(load_nodes, dtype=bool)
        nodes = nodes & present
        nodes[feeder.slack_index] = False
        self.load_nodes = nodes
        self._add_node_loads(kv_ln)
        self._map_nodes()

    # ------------------------------------------------------------------ set-up
    def _scale_spot_loads(self, scale: float) -> None:
        loads = self.circuit.Loads
        for _ in _each(loads):
            loads.kW, loads.kvar = loads.kW * scale, loads.kvar * scale

    def _add_node_loads(self, kv_ln: np.ndarray) -> None:
        lo, hi = LOAD_V_RANGE_PU
        rows, cols = np.nonzero(self.load_nodes)
        for i, ph in zip(rows, cols, strict=True):
            self.text.Command = (
                f"New Load.pvc_{i}_{ph + 1} bus1={self.names[i]}.{ph + 1} phases=1 conn=wye "
                f"kV={float(kv_ln[i])!r} kW=0 kvar=0 model=1 vminpu={lo} vmaxpu={hi} Vlowpu=0.01"
            )
        # the loads by their index among the circuit's loads (set by index: no name look-up)
        loads = self.circuit.Loads
        position = dict((loads.Name, loads.idx) for _ in _each(loads))  # noqa: C402
        self._load_idx = [position[f"pvc_{i}_{ph + 1}"] for i, ph in zip(rows, cols, strict=True)]
        self._load_rows, self._load_cols = rows, cols

    def _map_nodes(self) -> None:
        """Where each of OpenDSS's node voltages goes in the (n_bus, 3) table."""
        index = {n: i for i, n in enumerate(self.names)}
        rows, cols = [], []
        for node in self.circuit.AllNodeNames:
            bus, ph = node.lower().rsplit(".", 1)
            rows.append(index[bus])
            cols.append(int(ph) - 1)
        rows, cols = np.array(rows), np.array(cols)
        self._node_keep = (cols >= 0) & (cols < 3)
        self._node_base_v = self.kv_ln[rows] * 1e3
        self._node_rows, self._node_cols = rows, cols

    # ------------------------------------------------------------------ a step
    def set_tap(self, regulator: DssRegulator, tap: int) -> None:
        """Set a regulator's tap position (-16..16) on its transformer's winding."""
        tr = self.circuit.Transformers
        tr.Name = regulator.transformer
        tr.Wdg = regulator.winding
        tr.Tap = 1.0 + TAP_STEP * int(tap)

    def solve(self, p_kw: np.ndarray, q_kvar: np.ndarray) -> np.ndarray:
        """Solve the network for the given load of every node.

        Parameters
        ----------
        p_kw, q_kvar : numpy.ndarray, shape (n_bus, 3)
            Net load of every bus and phase [kW], [kvar], load positive (PV negative).
            Nodes absent from the network are ignored.

        Returns
        -------
        numpy.ndarray, shape (n_bus, 3)
            Voltage magnitude of every phase [p.u. of the bus's line-to-neutral base],
            NaN where the bus has no such phase.

        Raises
        ------
        OpenDssError
            The solution did not converge.
        """
        loads = self.circuit.Loads
        p = np.asarray(p_kw, dtype=float)[self._load_rows, self._load_cols]
        q = np.asarray(q_kvar, dtype=float)[self._load_rows, self._load_cols]
        for k, idx in enumerate(self._load_idx):
            loads.idx = idx
            loads.kW = p[k]
            loads.kvar = q[k]
        sol = self.circuit.Solution
        sol.Solve()
        if not sol.Converged:
            raise OpenDssError(f"OpenDSS did not converge in {sol.Iterations} iterations")
        return self.voltages()

    def voltages(self) -> np.ndarray:
        """The last solution's phase voltages [p.u.], shape (n_bus, 3), NaN where absent."""
        return np.abs(self.phasors())

    def phasors(self) -> np.ndarray:
        """The last solution's phase-to-neutral voltage phasors [p.u. of each bus's
        line-to-neutral base], shape (n_bus, 3), NaN where a phase is absent."""
        v = np.full((len(self.names), 3), complex(np.nan, 0.0))
        volts = np.asarray(self.circuit.AllBusVolts, dtype=float).view(complex)
        k = self._node_keep
        v[self._node_rows[k], self._node_cols[k]] = volts[k] / self._node_base_v[k]
        return v

    @property
    def iterations(self) -> int:
        return int(self.circuit.Solution.Iterations)

    def losses_kw(self) -> float:
        """The network's losses in the last solution [kW]."""
        return float(self.circuit.Losses[0]) / 1e3

    def regulator_voltage_pu(self, regulator: DssRegulator) -> float:
        """The voltage a regulator's control sees [p.u. of its 120-V base]: its potential
        transformer's voltage less the line drop compensator's ``(R + jX) I / CTprim``.

        Notes
        -----
        .. math:: V_{comp} = \\frac{V_{w}}{n_{PT}} - (R + jX) \\frac{I_{w}}{I_{CT}}

        with :math:`V_w` the winding's phase-to-neutral voltage and :math:`I_w` the current
        it delivers to the feeder (Kersting 2017, sec 7.4, the line drop compensator).
        """
        c = self.circuit
        c.SetActiveElement(f"Transformer.{regulator.transformer}")
        el = c.ActiveCktElement
        n_cond = el.NumConductors
        v = np.asarray(el.Voltages).reshape(-1, 2)
        i = np.asarray(el.Currents).reshape(-1, 2)
        k = (regulator.winding - 1) * n_cond + (regulator.phase - 1 if el.NumPhases > 1 else 0)
        v_w = complex(*v[k])
        i_w = -complex(*i[k])  # the current into the terminal, negated: toward the feeder
        v_comp = v_w / regulator.ptratio - complex(regulator.r_v, regulator.x_v) * (
            i_w / regulator.ctprim
        )
        return abs(v_comp) / 120.0

    def set_capacitor(self, capacitor: DssCapacitor, on: bool) -> None:
        """Switch a capacitor bank (all its steps) on or off."""
        caps = self.circuit.Capacitors
        caps.Name = capacitor.name
        caps.States = [int(on)] * caps.NumSteps

    def tap_of(self, regulator: DssRegulator) -> int:
        """A regulator's tap position, from its transformer's winding tap."""
        tr = self.circuit.Transformers
        tr.Name = regulator.transformer
        tr.Wdg = regulator.winding
        return int(round((tr.Tap - 1.0) / TAP_STEP))
