"""Conversion between a :class:`~pvcosim.grid.feeders.Feeder` and a pandapower network.

- :func:`from_pandapower`: a radial, single-voltage-level pandapower network (lines, loads,
  static generators, one external grid) as a feeder; every element this model has no place
  for is reported at once (:class:`~pvcosim.grid.feeders.FeederFileError`);
- :func:`to_pandapower`: the equivalent pandapower network of a feeder (cross-checks and
  benchmarks; pandapower is a test dependency, imported there).
"""

from __future__ import annotations

import numpy as np

from pvcosim.grid.feeders import Feeder, FeederFileError

__all__ = ["from_pandapower", "to_pandapower"]

_PP_REJECT = (
    ("trafo", "two-winding transformers"),
    ("trafo3w", "three-winding transformers"),
    ("gen", "voltage-controlled generators (PV buses)"),
    ("shunt", "shunts"),
    ("impedance", "impedance elements"),
    ("ward", "ward equivalents"),
    ("xward", "extended ward equivalents"),
    ("storage", "storage units"),
    ("motor", "motors"),
    ("dcline", "DC lines"),
    ("asymmetric_load", "asymmetric loads"),
    ("asymmetric_sgen", "asymmetric static generators"),
)


def _in_service(df):
    return df[df["in_service"].astype(bool)] if "in_service" in df else df


def from_pandapower(net, *, name: str | None = None, bus_offset: int = 1) -> Feeder:
    """Convert a radial, single-voltage-level pandapower network to a :class:`Feeder`.

    Parameters
    ----------
    net : pandapower.auxiliary.pandapowerNet
        In-service elements are taken: buses, lines (``r = r_ohm_per_km * length_km /
        parallel``, likewise x), loads (``p_mw * scaling``, constant power), static
        generators (as negative loads, the project's sign convention) and exactly one
        external grid (the slack). Open line switches take the line out.
    name : str, optional
        Feeder name; default ``net.name`` or ``"pandapower"``.
    bus_offset : int, optional
        Feeder bus number = pandapower bus index + ``bus_offset``; the default 1 maps
        ``case33bw`` (indices 0..32) to the Baran & Wu numbering 1..33.

    Returns
    -------
    Feeder
        ``base_kv`` = the buses' ``vn_kv``, ``base_mva`` = ``net.sn_mva``. The external
        grid's ``vm_pu`` is not part of a Feeder: pass it as ``v_slack_pu`` to the power flow.

    Raises
    ------
    FeederFileError
        Listing every problem at once: in-service elements this model has no place for
        (transformers, PV generators, shunts, wards, ...), line shunt capacitance or
        conductance, voltage-dependent (ZIP) load shares, bus-bus switches, several voltage
        levels, not exactly one external grid, and every :meth:`Feeder.validate` finding
        (meshed, disconnected, ...).
    """
    label = f"pandapower net {getattr(net, 'name', '') or ''}".strip()
    problems, lines = _unsupported(net)
    if problems:
        raise FeederFileError(label or "pandapower net", problems)
    buses, ext, loads = _in_service(net.bus), _in_service(net.ext_grid), _in_service(net.load)
    idx = np.array(sorted(buses.index.astype(int).tolist()), dtype=np.int64)
    p, q = _bus_loads_kw(net, idx, loads)
    par = lines["parallel"].to_numpy(dtype=float) if "parallel" in lines else 1.0
    length = lines["length_km"].to_numpy(dtype=float)
    feeder = Feeder(
        name=name or (getattr(net, "name", "") or "pandapower"),
        bus=idx + bus_offset,
        slack_bus=int(ext["bus"].iloc[0]) + bus_offset,
        base_kv=float(buses["vn_kv"].to_numpy(dtype=float)[0]),
        base_mva=float(net.sn_mva),
        from_bus=lines["from_bus"].to_numpy(dtype=np.int64) + bus_offset,
        to_bus=lines["to_bus"].to_numpy(dtype=np.int64) + bus_offset,
        r_ohm=lines["r_ohm_per_km"].to_numpy(dtype=float) * length / par,
        x_ohm=lines["x_ohm_per_km"].to_numpy(dtype=float) * length / par,
        p_kw=p,
        q_kvar=q,
    )
    problems = feeder.validate()
    if problems:
        raise FeederFileError(label or "pandapower net", problems)
    return feeder


def _unsupported(net) -> tuple[list[str], object]:
    """Every in-service element or property this model has no place for, and the lines taken
    (in service, not opened by a switch, between in-service buses)."""
    problems: list[str] = []
    for table, what in _PP_REJECT:
        df = getattr(net, table, None)
        if df is not None and len(df) and len(_in_service(df)):
            problems.append(
                f"{len(_in_service(df))} in-service {what} (net.{table}) are not supported "
                "(only lines, loads, static generators and one external grid)"
            )
    buses = _in_service(net.bus)
    kv = np.unique(buses["vn_kv"].to_numpy(dtype=float))
    if kv.size != 1:
        problems.append(f"buses have several nominal voltages {kv.tolist()} kV; need one level")
    ext = _in_service(net.ext_grid)
    if len(ext) != 1:
        problems.append(f"need exactly one in-service external grid (slack), found {len(ext)}")
    sw = net.switch if hasattr(net, "switch") else None
    open_lines: set[int] = set()
    if sw is not None and len(sw):
        bb = sw[(sw["et"] == "b") & sw["closed"].astype(bool)]
        if len(bb):
            problems.append(f"{len(bb)} closed bus-bus switch(es) are not supported")
        ls = sw[(sw["et"] == "l") & ~sw["closed"].astype(bool)]
        open_lines = set(ls["element"].astype(int).tolist())
    in_bus = set(buses.index.astype(int).tolist())
    lines = _in_service(net.line)
    lines = lines[
        ~lines.index.isin(sorted(open_lines))
        & lines["from_bus"].isin(in_bus)
        & lines["to_bus"].isin(in_bus)
    ]
    for col, what in (("c_nf_per_km", "shunt capacitance"), ("g_us_per_km", "shunt conductance")):
        if col in lines and np.any(lines[col].to_numpy(dtype=float) != 0):
            bad = lines.index[lines[col].to_numpy(dtype=float) != 0].tolist()
            problems.append(
                f"lines {bad[:10]}{'...' if len(bad) > 10 else ''} have {what} "
                f"({col} != 0), which this model does not include"
            )
    loads = _in_service(net.load)
    for col in (
        "const_z_p_percent",
        "const_i_p_percent",
        "const_z_q_percent",
        "const_i_q_percent",
        "const_z_percent",
        "const_i_percent",
    ):
        if col in loads and np.any(loads[col].fillna(0).to_numpy(dtype=float) != 0):
            problems.append(f"loads with {col} != 0: only constant-power loads are supported")
    return problems, lines


def _bus_loads_kw(net, idx: np.ndarray, loads) -> tuple[np.ndarray, np.ndarray]:
    """``(p_kw, q_kvar)`` of every bus of ``idx`` (pandapower indices): the loads' scaled
    powers less the static generators' (negative loads)."""
    pos = {b: i for i, b in enumerate(idx.tolist())}
    p = np.zeros(idx.size)
    q = np.zeros(idx.size)
    scal = loads["scaling"].to_numpy(dtype=float) if "scaling" in loads else 1.0
    lb = np.array([pos.get(int(b), -1) for b in loads["bus"]], dtype=np.int64)
    ok = lb >= 0
    np.add.at(p, lb[ok], (loads["p_mw"].to_numpy(dtype=float) * scal * 1e3)[ok])
    np.add.at(q, lb[ok], (loads["q_mvar"].to_numpy(dtype=float) * scal * 1e3)[ok])
    sgen = _in_service(net.sgen)
    if len(sgen):
        gscal = sgen["scaling"].to_numpy(dtype=float) if "scaling" in sgen else 1.0
        gb = np.array([pos.get(int(b), -1) for b in sgen["bus"]], dtype=np.int64)
        gok = gb >= 0
        np.add.at(p, gb[gok], -(sgen["p_mw"].to_numpy(dtype=float) * gscal * 1e3)[gok])
        np.add.at(q, gb[gok], -(sgen["q_mvar"].to_numpy(dtype=float) * gscal * 1e3)[gok])
    return p, q


def to_pandapower(feeder: Feeder, *, bus_offset: int = 1, v_slack_pu: float = 1.0):
    """A pandapower network with the same data (for cross-checks and benchmarks).

    Buses get pandapower index ``bus - bus_offset`` (so ``from_pandapower(to_pandapower(f))``
    returns the same numbering), lines of 1 km with ``r_ohm_per_km = r_ohm`` and no shunt,
    one constant-power load per bus with a nonzero standard load, an external grid at the
    slack with ``vm_pu = v_slack_pu``; ``sn_mva = base_mva``. Needs pandapower (a test
    dependency), imported here.
    """
    import pandapower as pp

    problems = feeder.validate()
    if problems:
        raise FeederFileError(f"feeder {feeder.name!r}", problems)
    net = pp.create_empty_network(name=feeder.name, sn_mva=feeder.base_mva)
    off = int(bus_offset)
    pp.create_buses(
        net,
        feeder.n_bus,
        vn_kv=feeder.base_kv,
        index=(feeder.bus - off).tolist(),
        name=[str(b) for b in feeder.bus.tolist()],
    )
    pp.create_lines_from_parameters(
        net,
        (feeder.from_bus - off).tolist(),
        (feeder.to_bus - off).tolist(),
        length_km=1.0,
        r_ohm_per_km=feeder.r_ohm,
        x_ohm_per_km=feeder.x_ohm,
        c_nf_per_km=0.0,
        max_i_ka=1.0,
    )
    has = (feeder.p_kw != 0) | (feeder.q_kvar != 0)
    if np.any(has):
        pp.create_loads(
            net,
            (feeder.bus[has] - off).tolist(),
            p_mw=feeder.p_kw[has] / 1e3,
            q_mvar=feeder.q_kvar[has] / 1e3,
        )
    pp.create_ext_grid(net, int(feeder.slack_bus - bus_offset), vm_pu=v_slack_pu, va_degree=0.0)
    return net
