"""The four control set-ups of the IEEE 123-node feeder side by side, over seeds and days
(docs/cases/ieee123.md): no control, volt-var inverters, building control, both.

Each set-up is a shipped scenario (deploy/scenarios/ieee123_none.toml, ieee123.toml,
ieee123_buildings.toml, ieee123_both.toml): the same feeder, houses, PV and regulators, only
the control differs. Every (seed, day) pair is run once per set-up, through ``pvcosim run``
as ``pvcosim cases`` runs its cases (a run already complete in ``--out`` is not run again);
then the tables, the effects of each set-up against no control on the same pair, and the
figures are written. Run from the checkout::

    .venv/bin/python validation/ieee123_study.py --out out/ieee123 --seeds 3 \\
        --days synthetic:2019-07-15,epw:07-17 --jobs 2 \\
        --doc docs/cases/ieee123.md --figures docs/cases/ieee123

(about 25 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from pvcosim.cases.run import RunSpec, execute, parse_day, parse_seeds, plan_runs
from pvcosim.grid.opendss import dss_script_of, read_network
from pvcosim.report.axes import legend_below
from pvcosim.report.feeder_map import bus_coordinates, phase_map
from pvcosim.report.style import pyplot, save_figure
from pvcosim.scenario import ScenarioError

#: The set-ups: scenario (deploy/scenarios/<name>.toml) -> label.
SETUPS = {
    "ieee123_none": "no control",
    "ieee123": "volt-var",
    "ieee123_buildings": "buildings",
    "ieee123_both": "both",
}

#: The table's rows: (title, unit, a function of a run's metrics and bus table).
BUS = 85


def _rows():
    def m(key):
        return lambda met, _b: met.get(key)

    def pv_kwh(_m, t):
        return float(t["bus"].p_pv_kw.sum()) / 60.0

    def pv_kvarh(_m, t):
        return float(t["bus"].q_pv_kvar.sum()) / 60.0

    def mean_tap(name):
        return lambda _m, t: float(t["system"][f"tap_{name}"].mean())

    return [
        ("ANSI excursion, phase a, all buses", "p.u.-min", m("ansi_excursion_a_pu_min")),
        ("ANSI excursion, phase b, all buses", "p.u.-min", m("ansi_excursion_b_pu_min")),
        ("ANSI excursion, phase c, all buses", "p.u.-min", m("ansi_excursion_c_pu_min")),
        (f"ANSI excursion, bus {BUS} phase c", "p.u.-min", m(f"ansi_excursion_bus{BUS}_c_pu_min")),
        ("highest voltage, phase a", "p.u.", m("v_max_a_pu")),
        ("highest voltage, phase b", "p.u.", m("v_max_b_pu")),
        ("highest voltage, phase c", "p.u.", m("v_max_c_pu")),
        (
            "lowest voltage, any phase",
            "p.u.",
            lambda met, _b: min(
                x
                for x in (met.get("v_min_a_pu"), met.get("v_min_b_pu"), met.get("v_min_c_pu"))
                if x is not None
            ),
        ),  # fmt: skip
        ("largest voltage unbalance", "%", m("unbalance_max_pct")),
        ("regulator tap operations (7 phases)", "count", m("svr_tap_operations")),
        ("mean tap, head regulator (creg1a)", "steps", mean_tap("creg1a")),
        ("mean tap, regulator 4 phase a (creg4a)", "steps", mean_tap("creg4a")),
        ("HVAC starts per unit", "count", m("hvac_starts_per_unit")),
        ("discomfort, base band", "°C·h per house", m("discomfort_base_band_c_h")),
        ("worst zone excess, base band", "°C", m("zone_excess_max_base_band_c")),
        ("energy shifted", "kWh", m("energy_shifted_kwh")),
        ("PV energy", "kWh", pv_kwh),
        ("PV reactive energy (injected +)", "kvarh", pv_kvarh),
    ]


def _spread(values) -> str:
    vals = [v for v in values if v is not None and np.isfinite(v)]
    if not vals:
        return "-"
    med = statistics.median(vals)
    return f"{med:.4g} [{min(vals):.4g}-{max(vals):.4g}]"


def tabulate(runs: list[RunSpec]) -> tuple[str, dict]:
    """The markdown of the set-ups' table and of the effects, and the values behind them."""
    rows = _rows()
    values: dict[str, dict[str, list]] = {s: {t: [] for t, _, _ in rows} for s in SETUPS}
    by_pair: dict[tuple, dict[str, dict]] = {}
    for spec in runs:
        met = json.loads((spec.out / "metrics.json").read_text())
        bus = pd.read_parquet(spec.out / "bus.parquet", columns=["p_pv_kw", "q_pv_kvar"])
        tables = {"bus": bus, "system": pd.read_parquet(spec.out / "system.parquet")}
        got = {t: f(met, tables) for t, _, f in rows}
        for t, v in got.items():
            values[spec.case][t].append(v)
        by_pair.setdefault((spec.seed, spec.day.label), {})[spec.case] = got
    head = "| quantity | unit | " + " | ".join(SETUPS.values()) + " |"
    lines = [head, "| --- | --- |" + " --- |" * len(SETUPS)]
    for t, unit, _ in rows:
        cells = [_spread(values[s][t]) for s in SETUPS]
        lines.append(f"| {t} | {unit} | " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    effects = _effects(by_pair)
    return table + "\n\n" + effects, {"values": values}


def _effects(by_pair) -> str:
    """Each set-up against no control on the same (seed, day): the change of the excursion
    per phase, of the highest voltage and of the tap operations, with how often it is a cut."""
    checks = [
        ("ANSI excursion, phase a, all buses", "excursion a"),
        ("ANSI excursion, phase b, all buses", "excursion b"),
        ("ANSI excursion, phase c, all buses", "excursion c"),
        (f"ANSI excursion, bus {BUS} phase c", f"excursion at bus {BUS} (c)"),
        ("regulator tap operations (7 phases)", "tap operations"),
    ]
    out = ["| set-up | " + " | ".join(name for _, name in checks) + " |",
           "| --- |" + " --- |" * len(checks)]  # fmt: skip
    for setup, label in list(SETUPS.items())[1:]:
        cells = []
        for key, name in checks:
            ratios, cut = [], 0
            for pair in by_pair.values():
                base, this = pair["ieee123_none"][key], pair[setup][key]
                if base:
                    ratios.append(this / base)
                cut += this < base
            cells.append(f"x{_spread(ratios)}, lower in {cut} of {len(by_pair)}")
            EFFECTS[(setup, name)] = (statistics.median(ratios), cut, len(by_pair))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(out)


#: (set-up, effect) -> (median ratio to no control, pairs where lower, pairs): filled by
#: :func:`_effects`, read by :func:`_findings`.
EFFECTS: dict[tuple[str, str], tuple[float, int, int]] = {}


def _findings() -> str:
    """What the effects table says, in words, its numbers from this study's runs."""

    def e(setup, name):
        r, cut, n = EFFECTS[(setup, name)]
        return f"x{r:.2f} (lower in {cut} of {n})"

    b85 = f"excursion at bus {BUS} (c)"
    return (
        "## Findings\n\n"
        "Each set-up against no control on the same (seed, day): the same feeder, houses, "
        "weather and PV, the regulators by the same rule; only the control differs. Building "
        "control comes, as in the paper's Case 3, with the regulators waiting for the "
        'controller\'s flexibility (`grid.svr.coordination = "flexibility_first"`): the '
        "two change together in `buildings` and `both`.\n\n"
        f"- **Volt-var** (Category B) cuts the regulators' tap operations "
        f"{e('ieee123', 'tap operations')} and the excursion at bus {BUS} "
        f"{e('ieee123', b85)}, on the feeder's phase c {e('ieee123', 'excursion c')} and b "
        f"{e('ieee123', 'excursion b')}, on phase a {e('ieee123', 'excursion a')}: the "
        "reactive current the inverters absorb reaches the regulators' line drop "
        "compensators as load, and the head regulator and regulator 4 raise their taps (their "
        'mean taps in the table; docs/grid.md, "Regulators").\n'
        f"- **Building control** holds bus {BUS}'s phase c, the one bus and phase it watches: "
        f"the excursion there {e('ieee123_buildings', b85)}, on phase c "
        f"{e('ieee123_buildings', 'excursion c')}; with the regulators waiting for it, their "
        f"tap operations {e('ieee123_buildings', 'tap operations')}, but the phases it does "
        f"not watch drift: phase a {e('ieee123_buildings', 'excursion a')}, phase b "
        f"{e('ieee123_buildings', 'excursion b')}. On an unbalanced feeder one control point "
        "does not stand for the others.\n"
        f"- **Both** keep the tap operations down ({e('ieee123_both', 'tap operations')}) and "
        f"cut phases a and c ({e('ieee123_both', 'excursion a')}, "
        f"{e('ieee123_both', 'excursion c')}); phase b {e('ieee123_both', 'excursion b')}.\n"
        "- The comfort and the HVAC starts barely move (the table).\n\n"
        "The controller predicts with the feeder's positive-sequence LinDistFlow "
        "(docs/grid.md): against OpenDSS's own sensitivities of bus 85's phase c to each "
        "node's load its per-node values correlate at 0.30 and sum to 0.69 of OpenDSS's "
        "(`benchmarks/opendss_bench.py`, docs/performance.md): it sees the feeder's loading but "
        "not which phase a house is on.\n"
    )


def figures(runs: list[RunSpec], folder: Path) -> list[str]:
    """The voltage map by phase (the day's highest voltage at every bus and phase) of each
    set-up, bus 85's voltage and the taps over the day, for the first (seed, day) pair."""
    plt = pyplot()
    from matplotlib.colors import Normalize

    folder.mkdir(parents=True, exist_ok=True)
    first = (runs[0].seed, runs[0].day.label)
    pair = {r.case: r for r in runs if (r.seed, r.day.label) == first}
    net = read_network(dss_script_of("ieee123"))
    xy = bus_coordinates(net.feeder, net.bus_names, net.script.parent)
    tables = {s: pd.read_parquet(r.out / "bus.parquet") for s, r in pair.items()}
    fig, axes = plt.subplots(len(SETUPS), 3, figsize=(11, 3.3 * len(SETUPS)))
    norm, sc = Normalize(0.98, 1.07), None
    for row, (setup, label) in enumerate(SETUPS.items()):
        vmax = tables[setup].groupby("bus")[["v_a_pu", "v_b_pu", "v_c_pu"]].max()
        vals = vmax.reindex(net.bus).to_numpy()
        sc = phase_map(axes[row], net.feeder, xy, vals, norm=norm, cmap="viridis", title=label)
    fig.colorbar(sc, ax=axes, shrink=0.5, label="the day's highest voltage [p.u.]")
    names = ["ieee123_voltage_map.png"]
    save_figure(fig, folder / names[0])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for setup, label in SETUPS.items():
        b = tables[setup]
        v = b[b.bus == BUS].set_index("minute").v_c_pu
        ax1.plot(v.index / 60.0, v.to_numpy(), lw=0.9, label=label)
        sys_t = pd.read_parquet(pair[setup].out / "system.parquet")
        ax2.plot(sys_t.minute / 60.0, sys_t.filter(like="tap_creg4").sum(axis=1), lw=0.9,
                 label=label)  # fmt: skip
    ax1.axhline(1.05, color="k", lw=0.6, ls="--")
    ax1.set_ylabel(f"bus {BUS}, phase c [p.u.]")
    ax2.set_ylabel("regulator 4's taps, sum of 3 phases")
    ax2.set_xlabel("hour of the day")
    legend_below(fig, [ax1])
    names.append("ieee123_bus85_taps.png")
    save_figure(fig, folder / names[1])
    return names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/ieee123"))
    ap.add_argument("--seeds", default="3")
    ap.add_argument("--days", default="synthetic:2019-07-15,epw:07-17")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--houses", type=int)
    ap.add_argument("--minutes", type=int)
    ap.add_argument("--router", default="tcp/127.0.0.1:7521")
    ap.add_argument("--doc", type=Path)
    ap.add_argument("--figures", type=Path)
    a = ap.parse_args(argv)
    overrides = {}
    if a.houses:
        overrides["houses.count"] = a.houses
    if a.minutes:
        overrides["run.minutes"] = a.minutes
    seeds = parse_seeds(a.seeds, 2019)
    days = [parse_day(d) for d in a.days.split(",")]
    try:
        # the set-ups are shipped scenarios: the cases' plan runs them in the cases' folders
        runs = plan_runs(a.out, list(SETUPS), seeds, days, overrides)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    results = execute(runs, router=a.router, timeout_s=60.0, jobs=a.jobs, bus=BUS)
    failed = [r for r in results.values() if "error" in r]
    if failed:
        print(f"{len(failed)} run(s) failed; see their run.stderr", file=sys.stderr)
        return 1
    text, _ = tabulate(runs)
    print(text)
    if a.doc:
        names = figures(runs, a.figures) if a.figures else []
        command = "validation/ieee123_study.py " + " ".join(argv or sys.argv[1:])
        a.doc.write_text(_doc(text, names, a.figures, command, seeds, days))
    return 0


def _doc(text, names, folder, command, seeds, days) -> str:
    rel = [f"![{n}]({folder.name}/{n})" for n in names] if folder else []
    return (
        "# The IEEE 123-node feeder: volt-var inverters, building control, both\n\n"
        f"Made by `.venv/bin/python {command}`.\n"
        f"{len(seeds) * len(days)} (seed, day) pairs: seeds {', '.join(map(str, seeds))} x "
        f"weather days {', '.join(d.label for d in days)}; each cell median [min-max] over "
        "them.\n\n"
        "The set-ups (deploy/scenarios): `ieee123_none.toml` (no control), `ieee123.toml` "
        "(IEEE 1547-2018 Category B volt-var on every PV inverter, kVA rating 1.1 x the PV), "
        "`ieee123_buildings.toml` (the paper's priority strategy on bus 85's phase c, the "
        "regulators after the load flexibility) and `ieee123_both.toml`; 1,000 houses, each "
        "on one phase of a load bus, PV at each bus's capacity, the feeder's four regulators "
        "(seven phases) by pvcosim's rule after a 60-s delay. Excursions are ANSI C84.1 range "
        "A (0.95-1.05 p.u.), summed over every bus of a phase or at bus 85's phase c.\n\n"
        + text
        + "\n\n"
        + _findings()
        + "\n"
        + "\n\n".join(rel)
        + "\n"
    )


if __name__ == "__main__":
    sys.exit(main())
