"""``pvcosim cases``: the paper's five cases (Table 1) over seeds and weather days, with the paper.

Every case of deploy/scenarios/case1.toml ... case5.toml is run for every seed and weather day
asked for (an ensemble; by default one seed and the scenario's own day), each run its own
``pvcosim run`` process set (every service its own process), several runs at once if
``jobs > 1``. Results go to ``DIR/runs/<day>/seed-<seed>/<case>/`` as they finish, and
``DIR/summary.json`` (``{"runs": [{"case", "seed", "day", "metrics", "quantities"}]}``, the
metrics.json keys and the quantities the paper reports) is rewritten after every run, so an
interrupted ensemble keeps what it computed and a second call resumes it (a finished run with
the same scenario is not run again). ``DIR/comparison.md`` puts each quantity as median
[min-max] over the runs beside the paper and says, for each of the paper's effects, in how many
(day, seed) pairs it holds. Figures: the paper's figures of the first day and seed
(``DIR/figures``, ``DIR/runs/<day>/seed-<seed>/<case>/figures``) and the spread of the
headline quantities over the ensemble (``DIR/figures/ensemble.png``).
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

CASES = ("case1", "case2", "case3", "case4", "case5")

# The paper's reported figures (sections 4.1-4.4 and 5).
#: The paper's set-up (houses, minutes): its values compare only with runs of it.
PAPER_SETUP = (100, 1440)

PAPER: dict[str, dict[str, Any]] = {
    "case1": {"min_v33_pu": 0.93, "excursion_pu_min": 1.4799, "load_peak_share": "~0.75"},
    "case2": {"taps": 15, "cycles_total": 4373, "cycles_per_unit": 44, "zone_exc_c": "< 0.3"},
    "case3": {"taps": 4, "cycles_total": 4870, "cycles_per_unit": 49, "zone_exc_c": "< 0.3"},
    "case4": {"min_v33_pu": 0.94, "excursion_pu_min": 0.3971},
    "case5": {"excursion_pu_min": 0.0088, "above_base_c": "~1.5"},
}

#: Rows of the comparison table: quantity key, label.
QUANTITIES = (
    ("taps", "SVR tap operations"),
    ("cycles_total", "HVAC cycles, all houses"),
    ("cycles_per_unit", "HVAC cycles per unit"),
    ("hvac_kwh_per_house", "HVAC electricity per house [kWh]"),
    ("zone_exc_c", "largest zone excursion outside the deadband [°C]"),
    ("zone_exc_commanded_c", "of which in on/off periods a command began [°C]"),
    ("zone_exc_thermostat_c", "of which in periods the thermostat began [°C]"),
    ("commanded_switches", "HVAC switchings a command made"),
    ("above_base_c", "largest zone temperature above 23.25 °C (the base band) [°C]"),
    ("min_v33_pu", "lowest bus-33 voltage [p.u.]"),
    ("excursion_pu_min", "ANSI excursion at bus 33 [p.u.-min]"),
    ("excursion_sustained_pu_min", "of which sustained: excursion of the hourly mean [p.u.-min]"),
    ("used_hvac_kw_min", "HVAC flexibility procured [kW-min]"),
    ("used_dhw_kw_min", "DHW flexibility procured [kW-min]"),
    ("against_band", "switchings against the band (HVAC + DHW)"),
    ("load_peak_share", "15-minute peak of the building load / feeder capacity (4548.5 kVA)"),
    ("house_peak_kw", "houses.house_peak_kw, the scaling that gives it [kW]"),
)


def scenario_dir() -> Path:
    from pvcosim import deploy

    return Path(deploy.__file__).parent / "scenarios"


# --------------------------------------------------------------------------- weather days
@dataclass(frozen=True)
class Day:
    """One weather day of an ensemble: a label (folder name) and the scenario keys it sets."""

    label: str
    overrides: dict[str, Any] = field(default_factory=dict)


def parse_day(text: str) -> Day:
    """A weather day from ``SOURCE:DATE`` (or ``scenario``: the case files' own weather).

    ``synthetic:2019-07-15`` is the seeded synthetic Tucson day of that date;
    ``epw:07-22`` / ``tmy3:07-22`` a day of the measured Tucson typical year shipped with
    pvcosim (``weather.path`` may be set with ``--set`` for another file). The scenario
    validation checks the date and the source.
    """
    text = text.strip()
    if text in ("", "scenario"):
        return Day("scenario")
    source, sep, date = text.partition(":")
    if not sep or not date:
        raise ValueError(f"weather day {text!r}: expected SOURCE:DATE, e.g. synthetic:2019-07-15")
    label = f"{source}-{date}".replace("/", "-").replace(":", "-")
    return Day(label, {"weather.source": source, "weather.date": date})


MAX_SEED_COUNT = 100


def parse_seeds(text: str | int | None, default: int) -> list[int]:
    """``"5"`` -> five seeds from ``default`` on (2019, 2020, ...); ``"1,7,9"`` -> those;
    ``"2019,"`` -> the seed 2019 alone; ``"3-6"`` -> 3, 4, 5, 6.

    Raises
    ------
    ValueError
        For a count above :data:`MAX_SEED_COUNT` (``--seeds 2019`` meant as a seed would
        otherwise start 2019 runs per case) or anything unreadable.
    """
    if text is None:
        return [default]
    text = str(text).strip()
    try:
        if "," in text:
            return [int(x) for x in text.split(",") if x.strip()]
        if "-" in text[1:]:
            a, b = text.split("-", 1)
            return list(range(int(a), int(b) + 1))
        n = int(text)
    except ValueError:
        raise ValueError(
            f"--seeds {text!r}: a count (5), a list (1,7,9) or a range (3-6)"
        ) from None
    if not 1 <= n <= MAX_SEED_COUNT:
        raise ValueError(
            f"--seeds {n}: a count must be 1..{MAX_SEED_COUNT}; for the seed {n} alone write "
            f"--seeds {n},"
        )
    return [default + i for i in range(n)]


# --------------------------------------------------------------------------- one run's numbers
def _metrics(d: Path) -> dict[str, Any]:
    return json.loads((d / "metrics.json").read_text())


def _bus_v(d: Path, bus: int) -> pd.Series:
    b = pd.read_parquet(d / "bus.parquet", filters=[("bus", "==", bus)])
    return b.set_index("minute").v_pu


def _excursion(v_pu: pd.Series) -> float:
    """ANSI C84.1 range A excursion: the sum over minutes of the distance outside 0.95-1.05 p.u.
    [p.u.-min]."""
    from pvcosim.report import ANSI_PU

    lo, hi = ANSI_PU
    return float((np.maximum(lo - v_pu, 0) + np.maximum(v_pu - hi, 0)).sum())


def _usable_hvac(s: pd.DataFrame, side: str) -> pd.Series:
    """The HVAC flexibility a strategy could use toward ``side`` [kW]: its own count after its
    masks where it records one (``ctl_hvac_usable_*_kw``, the priority controller), else the
    ramp group's (after the lock-out and mode masks of the groups)."""
    col = f"ctl_hvac_usable_{side}_kw"
    if col in s and s[col].notna().any():
        return s[col].fillna(s[f"flex_hvac_{side}_kw"])
    return s[f"flex_hvac_{side}_kw"]


def tap_moves_taken_apart(
    system: pd.DataFrame, setpoint_pu: float, deadband_pu: float, exhausted_share: float = 0.98
) -> dict[str, Any]:
    """What the controller had in hand in the minute before each tap move (Case 3).

    A tap moves at minute k after the regulated voltage has been out of band since minute k-1
    (``grid.svr.delay_s = 60``); the controller saw that voltage at k-1 and its commands act at
    k. A raised tap needed ramp-down flexibility (switching load off), a lowered one ramp-up.
    The move came for lack of flexibility when the controller's report of k-1 said its
    flexibility in that direction was exhausted (``flex_exhausted``, after every mask its
    strategy applies; a run without reports: procured / available at or above
    ``exhausted_share``).

    Parameters
    ----------
    system : pandas.DataFrame
        ``system.parquet`` of one run: ``minute``, ``tap``, ``tap_moves``, ``v_control_pu``,
        the ``flex_*_kw`` and ``used_*_kw`` columns, and where recorded ``flex_exhausted``,
        ``tap_backstop`` and ``ctl_hvac_usable_*_kw``.
    setpoint_pu, deadband_pu : float
        The controller's band at its control bus [p.u.].
    exhausted_share : float, optional
        Procured / available at or above which the flexibility counts as exhausted where no
        report was recorded.

    Returns
    -------
    dict
        ``tap_move_minutes`` (minutes with a move, warm-up excluded), ``tap_moves_exhausted``
        (of them: the flexibility in the needed direction exhausted at k-1),
        ``tap_moves_backstop`` (made by the regulator's backstop, the flexibility not
        exhausted), ``tap_moves_band_before`` (the voltage inside the band at k-1, counted
        apart), ``procured_share_before_move`` (mean procured / usable at k-1 over the others),
        ``gap_before_move_pu`` (median distance outside the band at k-1 [p.u.]); None values
        where there was no move.
    """
    from pvcosim.control.voltage_control import ControlSettings

    s = system.set_index("minute").sort_index()
    s = s[s.index >= 0]
    moves = [int(k) for k in s.index[s.tap_moves.fillna(0) > 0] if k - 1 in s.index]
    band = ControlSettings(setpoint_pu, deadband_pu)
    lo, hi = band.lower_pu, band.upper_pu
    reported = "flex_exhausted" in s and s.flex_exhausted.notna().any()
    exhausted, inside, shares, gaps = 0, 0, [], []
    for k in moves:
        r = s.loc[k - 1]
        v = float(r.v_control_pu)
        if lo <= v <= hi:  # nothing to procure at k-1
            inside += 1
            continue
        raised = float(s.tap[k] - s.tap[k - 1]) > 0
        side = "down" if raised else "up"  # down: less load lifts an under-voltage
        usable = float(_usable_hvac(s, side)[k - 1] + r[f"flex_dhw_{side}_kw"])
        used = float(r[f"used_hvac_{side}_kw"] + r[f"used_dhw_{side}_kw"])
        share = used / usable if usable > 0 else 1.0
        if reported:
            exhausted += bool(r.flex_exhausted == (-1 if raised else 1))
        else:
            exhausted += share >= exhausted_share
        shares.append(share)
        gaps.append(v - hi if v > hi else lo - v)
    backstop = int(s.tap_backstop.fillna(0).gt(0).sum()) if "tap_backstop" in s else 0
    return {
        "tap_move_minutes": len(moves),
        "tap_moves_exhausted": exhausted,
        "tap_moves_backstop": backstop,
        "tap_moves_band_before": inside,
        "procured_share_before_move": float(np.mean(shares)) if shares else None,
        "gap_before_move_pu": float(np.median(gaps)) if gaps else None,
    }


def zone_excursion_by_cause(house: pd.DataFrame, deadband_c: float) -> dict[str, float]:
    """The largest zone excursion outside the band, apart by what began the unit's on or off
    period in which the zone left the band: a command of the controller or the thermostat.

    A status change at minute m was commanded when the zone temperature of m-1 (what the
    decision saw) lay strictly inside the band at the setpoint of m: a thermostat switches only
    at or past a bound (:func:`pvcosim.houses.thermostat.must_change`), so only a command moves
    a unit from inside it. Every minute belongs to the period its unit's last change began; an
    excursion (the minutes a zone stays outside the band) is the cause's of the period of its
    first minute, whatever the thermostat does once the lock-out lets it.

    Parameters
    ----------
    house : pandas.DataFrame
        ``house.parquet`` of one run: ``house``, ``minute``, ``t_zone_c``, ``hvac_on``,
        ``hvac_setpoint_c``.
    deadband_c : float
        The full thermostat deadband [C].

    Returns
    -------
    dict
        ``zone_exc_commanded_c``, ``zone_exc_thermostat_c``: the largest distance outside the
        band [C] over the excursions a command's period began and those a thermostat's did (0
        without any; an excursion under way at a house's first recorded minute, before any
        change, is neither's); ``commanded_switches``: the status changes a command made.
    """
    h = house.sort_values(["house", "minute"])
    half = 0.5 * float(deadband_c)
    t, sp = h.t_zone_c.to_numpy(float), h.hvac_setpoint_c.to_numpy(float)
    on = h.hvac_on.to_numpy(bool)
    same = np.r_[False, h.house.to_numpy()[1:] == h.house.to_numpy()[:-1]]
    t_prev = np.r_[np.nan, t[:-1]]
    changed = same & (on != np.r_[False, on[:-1]])
    inside = (t_prev > sp - half) & (t_prev < sp + half)
    commanded = changed & inside
    # the cause of each minute's period: that of the last change, carried forward per house
    # (1 command, 0 thermostat; unknown, NaN, before a house's first recorded change)
    start = np.where(changed, commanded.astype(float), np.where(same, np.nan, -1.0))
    cause = pd.Series(start).groupby(h.house.to_numpy()).ffill().to_numpy()
    outside = np.maximum(np.maximum(sp - half - t, t - sp - half), 0.0)
    out = outside > 0
    begins = out & ~np.r_[False, out[:-1] & same[1:]]
    event = np.cumsum(begins)  # the excursion each outside minute belongs to (1, 2, ...)
    by_cause = pd.Series(np.where(begins, cause, np.nan)).groupby(event).transform("first")
    by_cause = by_cause.to_numpy()
    return {
        "zone_exc_commanded_c": float(outside[out & (by_cause == 1.0)].max(initial=0.0)),
        "zone_exc_thermostat_c": float(outside[out & (by_cause == 0.0)].max(initial=0.0)),
        "commanded_switches": int(commanded.sum()),
    }


def flexibility_use(system: pd.DataFrame) -> dict[str, Any]:
    """How a controlled run used its flexibility, after every mask, per group and direction.

    For each direction (``down``: switching off, called for an under-voltage; ``up``): the
    minutes the controller called it (procured any of it, or reported it exhausted), the
    minutes it reported it exhausted (``flex_exhausted``), and over the called minutes the
    mean share of the usable HVAC flexibility (:func:`_usable_hvac`) and of the available DHW
    flexibility it procured (minutes with none of a group usable left out of its mean).

    Returns
    -------
    dict
        ``called_{d}_min``, ``exhausted_{d}_min``, ``hvac_share_{d}``, ``dhw_share_{d}`` for
        ``d`` in ``down``, ``up`` (shares None where it never called that direction).
    """
    s = system.set_index("minute").sort_index()
    s = s[s.index >= 0]
    out: dict[str, Any] = {}
    for side, report in (("down", -1), ("up", 1)):
        used_h, used_d = s[f"used_hvac_{side}_kw"].fillna(0), s[f"used_dhw_{side}_kw"].fillna(0)
        ex = s.flex_exhausted == report if "flex_exhausted" in s else pd.Series(False, s.index)
        called = (used_h + used_d > 0) | ex
        usable_h, avail_d = _usable_hvac(s, side)[called], s[f"flex_dhw_{side}_kw"][called]
        out[f"called_{side}_min"] = int(called.sum())
        out[f"exhausted_{side}_min"] = int(ex.sum())
        h = (used_h[called] / usable_h.where(usable_h > 0)).dropna()
        d = (used_d[called] / avail_d.where(avail_d > 0)).dropna()
        out[f"hvac_share_{side}"] = float(h.mean()) if len(h) else None
        out[f"dhw_share_{side}"] = float(d.mean()) if len(d) else None
    return out


def case_summary(d: Path) -> dict[str, Any]:
    """The quantities the paper reports, from one case's results."""
    m = _metrics(d)
    v33 = _bus_v(d, 33)
    exc33 = _excursion(v33)
    # The part of the excursion that an hour-long view sees: the 60-minute centred mean's own
    # excursion. What it leaves are minute-scale dips around a mean inside the range.
    hourly = v33.rolling(60, center=True, min_periods=1).mean()
    system = pd.read_parquet(d / "system.parquet")
    bus = pd.read_parquet(d / "bus.parquet", columns=["minute", "t_s", "p_load_kw", "q_load_kvar"])
    load = bus.groupby("t_s")[["minute", "p_load_kw", "q_load_kvar"]].agg(
        {"minute": "first", "p_load_kw": "sum", "q_load_kvar": "sum"}
    )
    # the building load's apparent power of every minute (the mean of its steps; a step of
    # several minutes holds through each of them)
    s_kva = np.hypot(load.p_load_kw, load.q_load_kvar).groupby(load.minute).mean()
    scenario = json.loads((d / "manifest.json").read_text())["scenario"]
    step_min = max(1, int(scenario["run"].get("step_s", 60)) // 60)
    if step_min > 1 and len(s_kva):
        s_kva = s_kva.reindex(range(s_kva.index.min(), s_kva.index.max() + step_min)).ffill()
    from pvcosim.loading import peak_share
    from pvcosim.plan import feeder_of

    capacity_kva = float(np.sum(feeder_of(scenario).s_kva))
    upper = scenario["houses"]["hvac_setpoint_c"] + 0.5 * scenario["houses"]["deadband_c"]
    house = pd.read_parquet(
        d / "house.parquet",
        columns=["house", "minute", "t_zone_c", "p_hvac_kw", "hvac_on", "hvac_setpoint_c"],
    )
    t_zone = house.t_zone_c
    against = (m.get("hvac_switches_against_band") or 0) + (m.get("dhw_switches_against_band") or 0)
    ctl = scenario.get("controller", {})
    taps: dict[str, Any] = {}
    if m["svr_tap_operations"] is not None and ctl.get("mode") == "voltage_support":
        taps = tap_moves_taken_apart(system, ctl["setpoint_pu"], ctl["deadband_pu"])
    if ctl.get("mode") == "voltage_support":
        taps.update(flexibility_use(system))
    taps.update(zone_excursion_by_cause(house, scenario["houses"]["deadband_c"]))
    return {
        **taps,
        # the set-up, to tell whether the paper's figures (100 houses, a day) compare
        "n_houses": int(m["n_houses"]),
        "minutes": int(m["minutes"]),
        "above_base_c": max(0.0, float(t_zone.max() - upper)),
        "taps": m["svr_tap_operations"],
        "cycles_total": m["hvac_cycles_total"],
        "cycles_per_unit": m["hvac_cycles_per_unit"],
        "hvac_kwh_per_house": float(house.p_hvac_kw.sum() / 60.0 / max(m["n_houses"], 1)),
        "zone_exc_c": m["zone_temp_excursion_max_c"],
        "min_v33_pu": float(v33.min()),
        "excursion_pu_min": exc33,
        "excursion_sustained_pu_min": _excursion(hourly),
        "used_hvac_kw_min": float((system.used_hvac_up_kw + system.used_hvac_down_kw).sum()),
        "used_dhw_kw_min": float((system.used_dhw_up_kw + system.used_dhw_down_kw).sum()),
        "against_band": int(against),
        # paper sec 4.3: "aggregate load close to (~75 % of) the feeder nominal capacity"
        "load_peak_share": peak_share(s_kva.to_numpy(), capacity_kva) if capacity_kva else None,
        # the scaling that gives it (calibrated per run by the studies: --peak-share)
        "house_peak_kw": float(scenario["houses"]["house_peak_kw"]),
    }


# --------------------------------------------------------------------------- the ensemble
@dataclass
class RunSpec:
    case: str
    seed: int
    day: Day
    out: Path
    overrides: dict[str, Any]
    tag: str = ""  # what else tells the run apart (e.g. its strategy)

    @property
    def label(self) -> str:
        return " ".join(x for x in (self.case, self.tag, f"seed {self.seed}", self.day.label) if x)


def _toml_value(value: Any) -> str:
    """A value as a TOML literal for ``--set`` (strings quoted; numbers, booleans, lists)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot pass {value!r} as a scenario value")


def plan_runs(out: Path, cases, seeds, days, overrides: dict[str, Any]) -> list[RunSpec]:
    """Every (day, seed, case) run with its folder and scenario overrides; the scenarios are
    loaded and validated here, every problem of every run reported at once."""
    from pvcosim.scenario import ScenarioError, load

    runs, errors = [], []
    for day in days:
        for seed in seeds:
            for case in cases:
                ov = {**overrides, **day.overrides, "run.seed": seed}
                try:
                    load(scenario_dir() / f"{case}.toml", ov)
                except ScenarioError as exc:
                    errors.extend(f"{case}, seed {seed}, day {day.label}: {e}" for e in exc.errors)
                d = out / "runs" / day.label / f"seed-{seed}" / case
                runs.append(RunSpec(case, seed, day, d, ov))
    if errors:
        raise ScenarioError(sorted(set(errors)), "pvcosim cases")
    return runs


def calibrate_loading(
    runs: list[RunSpec], peak_share: float | None, log=print, source: str = "pvcosim cases"
) -> dict[Path, Any]:
    """Scale every run's houses so that its Case 1 peaks at ``peak_share`` of the feeder.

    Each run's ``houses.house_peak_kw`` is set (in its overrides) to the value at which the
    15-minute peak of the whole building load in Case 1 of its day, seed and options is
    ``peak_share`` of the feeder's capacity (:func:`pvcosim.loading.calibrated_house_peak_kw`:
    the houses under their own thermostats, stepped in-process, as the building pools of its
    Case 1 would). So a run differs from another of its day and seed only by the options it
    names, not by the feeder's loading those options would bring. ``peak_share`` None keeps
    every run's scaling as its scenario gives it, and so does a run of less than a day: the
    peak of part of a day is not the day's (a night's half hour from a cold start would be
    scaled to 75 % of the feeder and its evening far past it), so it keeps its scenario's
    ``houses.house_peak_kw`` and the log says so.

    Returns
    -------
    dict
        ``{run folder: Loading}`` of every calibrated run (empty with ``peak_share`` None).

    Raises
    ------
    ScenarioError
        A run sets ``houses.house_peak_kw`` itself while the loading is calibrated.
    """
    from pvcosim.loading import calibrated_house_peak_kw
    from pvcosim.plan import MIN_PER_DAY
    from pvcosim.scenario import ScenarioError, load

    if peak_share is None:
        return {}
    clash = [s.label for s in runs if "houses.house_peak_kw" in s.overrides]
    if clash:
        raise ScenarioError(
            [f"{c}: houses.house_peak_kw is set by --peak-share (the loading is calibrated); "
             "pass --peak-share 0 to give the scaling yourself" for c in clash], source
        )  # fmt: skip
    out: dict[Path, Any] = {}
    seen: dict[str, float] = {}
    short = []
    for spec in runs:
        scenario = load(scenario_dir() / f"{spec.case}.toml", spec.overrides)
        if int(scenario["run"]["minutes"]) < MIN_PER_DAY:
            short.append(spec.label)
            continue
        try:
            loading = calibrated_house_peak_kw(scenario, peak_share)
        except ValueError as exc:
            raise ScenarioError([f"--peak-share: {exc} (pass --peak-share 0)"], source) from None
        spec.overrides = {**spec.overrides, "houses.house_peak_kw": loading.calibrated_kw}
        out[spec.out] = loading
        key = f"seed {spec.seed} {spec.day.label}"
        if seen.get(key) != loading.calibrated_kw:
            seen[key] = loading.calibrated_kw
            log(f"{spec.label}: houses.house_peak_kw {loading.calibrated_kw:.4g} kW for a Case 1 "
                f"peak at {peak_share:.0%} of the feeder")  # fmt: skip
    if short:
        log(f"{len(short)} run(s) record less than a day: the loading is not calibrated, they "
            "keep their scenario's houses.house_peak_kw")  # fmt: skip
    return out


def _already_done(spec: RunSpec) -> bool:
    """A finished run of the same scenario in the run's folder (resume)."""
    from pvcosim.scenario import load

    try:
        manifest = json.loads((spec.out / "manifest.json").read_text())
    except (OSError, ValueError):
        return False
    if manifest.get("status") != "completed" or not (spec.out / "metrics.json").exists():
        return False
    want = json.loads(json.dumps(load(scenario_dir() / f"{spec.case}.toml", spec.overrides)))
    return manifest.get("scenario") == want


def _command(spec: RunSpec, router: str, timeout_s: float) -> list[str]:
    scenario = str(scenario_dir() / f"{spec.case}.toml")
    cmd = [sys.executable, "-P", "-m", "pvcosim", "run", scenario, "--out", str(spec.out),
           "--router", router, "--quiet", "--timeout", str(timeout_s)]  # fmt: skip
    for key, value in spec.overrides.items():
        cmd += ["--set", f"{key}={_toml_value(value)}"]
    return cmd


def _split(endpoint: str) -> tuple[str, str, str]:
    """``(protocol, host, port)`` of an endpoint like ``tcp/127.0.0.1:7447``."""
    proto, _, rest = endpoint.partition("/")
    host, _, port = rest.rpartition(":")
    return proto, host, port


def _routers(router: str, jobs: int) -> list[str]:
    """One router endpoint per concurrent run: the given port, then the next ones."""
    proto, host, port = _split(router)
    if not port.isdigit():
        raise ValueError(f"--router {router!r}: expected e.g. tcp/127.0.0.1:7447")
    return [f"{proto}/{host}:{int(port) + i}" for i in range(jobs)]


def _listenable(endpoint: str) -> bool:
    """Whether ``endpoint``'s TCP port can be listened on now."""
    _, host, port = _split(endpoint)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, int(port)))
        except OSError:
            return False
    return True


def _another_port(endpoint: str) -> str:
    """``endpoint`` on a port the system finds free."""
    proto, host, _ = _split(endpoint)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return f"{proto}/{host}:{s.getsockname()[1]}"


#: A run whose router could not listen is started again on another port, this many times:
#: the services' own direct links listen on ports of the system's choosing, so a run in
#: flight may hold the next run's port (the message of
#: :func:`pvcosim.launch.processes.start_router`).
PORT_RETRIES = 2


def execute(
    runs: list[RunSpec],
    *,
    router: str,
    timeout_s: float,
    jobs: int = 1,
    log=print,
    on_result=None,
) -> dict[Path, dict[str, Any]]:
    """Run every spec not already done, ``jobs`` at a time; returns ``{run folder: entry}``.

    An entry is ``{"case", "seed", "day", "dir", "metrics", "quantities"}``, or ``"error"``
    (the run's stderr tail) instead of the results for a run that failed. ``on_result(results)``
    is called after every finished run (to write the summary as the runs come in). An
    interrupt stops the runs in flight (their launchers stop their services).
    """
    results: dict[Path, dict[str, Any]] = {}
    todo = []
    for spec in runs:
        if _already_done(spec):
            results[spec.out] = _entry(spec)
        else:
            todo.append(spec)
    log(f"{len(runs)} runs ({len(runs) - len(todo)} already done), {jobs} at a time")
    if on_result is not None:
        on_result(results)
    free = _routers(router, max(1, jobs))
    retries: dict[Path, int] = {}
    active: dict[subprocess.Popen, tuple[RunSpec, str, float]] = {}
    done = len(runs) - len(todo)
    try:
        while todo or active:
            while todo and free:
                spec = todo.pop(0)
                port = free.pop(0)
                if not _listenable(port):  # taken since (another run's direct links)
                    new = _another_port(port)
                    log(f"{spec.label}: {port} is in use, this run's router listens on {new}")
                    port = new
                spec.out.mkdir(parents=True, exist_ok=True)
                with open(spec.out / "run.stderr", "wb") as err_file:
                    proc = subprocess.Popen(
                        _command(spec, port, timeout_s),
                        stdout=subprocess.DEVNULL,
                        stderr=err_file,
                        stdin=subprocess.DEVNULL,
                        start_new_session=True,
                    )
                active[proc] = (spec, port, time.monotonic())
            time.sleep(0.2)
            for proc in [p for p in active if p.poll() is not None]:
                spec, port, t0 = active.pop(proc)
                free.append(port)
                err = "" if proc.returncode == 0 else \
                    (spec.out / "run.stderr").read_text(errors="replace").strip()  # fmt: skip
                if "cannot listen on" in err and retries.get(spec.out, 0) < PORT_RETRIES:
                    retries[spec.out] = retries.get(spec.out, 0) + 1
                    log(f"{spec.label}: its router could not listen on {port}; again")
                    todo.insert(0, spec)
                    continue
                done += 1
                what = f"[{done}/{len(runs)}] {spec.label}"
                if proc.returncode == 0:
                    results[spec.out] = _entry(spec)
                    q = results[spec.out]["quantities"]
                    log(f"{what}: {_short(q)} ({time.monotonic() - t0:.0f} s)")
                else:
                    results[spec.out] = {**_ids(spec), "error": err[-2000:]}
                    log(f"{what}: FAILED: {err.splitlines()[-1] if err else proc.returncode}")
                if on_result is not None:
                    on_result(results)
    finally:
        for proc in active:  # interrupted: stop the runs in flight (their launchers clean up)
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in active:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    return results


def default_jobs() -> int:
    """Runs at once by default: one per two cores (a run keeps about two cores busy: eight
    processes, measured 15 s of CPU for a 7 s day), at least one."""
    return max(1, (os.cpu_count() or 1) // 2)


def run_ensemble(
    out_dir: str | Path,
    *,
    router: str,
    timeout_s: float,
    cases=CASES,
    seeds: list[int] | None = None,
    days: list[Day] | None = None,
    jobs: int | None = None,
    overrides: dict[str, Any] | None = None,
    peak_share: float | None = None,
    figures: bool = True,
    formats: tuple[str, ...] = ("png",),
    log=print,
) -> Path:
    """Run every case for every seed and day; writes summary.json and comparison.md.

    ``peak_share``: scale every (day, seed) pair's houses so that its Case 1 peaks at this
    share of the feeder (:func:`calibrate_loading`; None: the scenarios' own scaling).
    Returns the path of comparison.md. Runs that fail are listed in summary.json with their
    error (and the command exits non-zero), the others are compared.
    """
    from pvcosim.scenario import DEFAULTS

    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    seeds = seeds or [DEFAULTS["run"]["seed"]]
    days = days or [Day("scenario")]
    runs = plan_runs(out, cases, seeds, days, dict(overrides or {}))
    calibrate_loading(runs, peak_share, log)
    summary_path = out / "summary.json"

    def write(results):
        _write_summary(summary_path, runs, results, seeds, days, cases)

    execute(runs, router=router, timeout_s=timeout_s, jobs=jobs or default_jobs(), log=log,
            on_result=write)  # fmt: skip
    summary = json.loads(summary_path.read_text())
    path = out / "comparison.md"
    path.write_text(comparison_markdown(summary, command=study_command(sys.argv[1:])))
    if figures:
        draw_figures(out, summary, formats)
        # the generic side-by-side view of pvcosim compare, on the first day and seed
        from pvcosim.api import compare

        first = [s.out for s in runs if s.seed == seeds[0] and s.day == days[0]
                 and (s.out / "metrics.json").exists()]  # fmt: skip
        if first:
            compare(first, out=out / "compare", formats=formats)
    return path


#: Options that change where or how fast a study runs, not what it computes.
_PLACE_OPTIONS = {"--out": 1, "--router": 1, "--jobs": 1, "--timeout": 1, "--log-level": 1,
                  "--quiet": 0}  # fmt: skip


def study_command(argv: list[str]) -> str | None:
    """The command line of a study without the options that only say where or how fast it
    ran (``--out``, ``--router``, ``--jobs``, ...): what to type to compute the same numbers,
    free of this machine's paths. None when there is no command line (called from Python)."""
    if not argv or argv[0] not in ("cases", "sensitivity", "strategies"):
        return None
    out, skip = [], 0
    for arg in argv:
        if skip:
            skip -= 1
            continue
        name = arg.split("=", 1)[0]
        if name in _PLACE_OPTIONS:
            skip = 0 if "=" in arg else _PLACE_OPTIONS[name]
            continue
        out.append(arg if " " not in arg and "'" not in arg else repr(arg))
    return " ".join(out)


def _ids(spec: RunSpec) -> dict[str, Any]:
    return {"case": spec.case, "seed": spec.seed, "day": spec.day.label,
            "dir": str(spec.out)}  # fmt: skip


def _entry(spec: RunSpec) -> dict[str, Any]:
    return {**_ids(spec), "metrics": _metrics(spec.out), "quantities": case_summary(spec.out)}


def _short(q: dict[str, Any]) -> str:
    parts = []
    if q.get("taps") is not None:
        parts.append(f"taps {q['taps']}")
    parts.append(f"excursion {q['excursion_pu_min']:.3f} p.u.-min")
    parts.append(f"cycles {q['cycles_per_unit']:.1f}/unit")
    parts.append(f"zone {q['zone_exc_c']:.2f} C")
    return ", ".join(parts)


def _write_summary(path: Path, runs, results, seeds, days, cases) -> None:
    def portable(entry: dict[str, Any]) -> dict[str, Any]:
        """The run folder relative to the summary's, so the folder can move."""
        d = Path(entry["dir"])
        if d.is_absolute() and d.is_relative_to(path.parent):
            entry = {**entry, "dir": str(d.relative_to(path.parent))}
        return entry

    data = {
        "cases": list(cases),
        "seeds": list(seeds),
        "days": [{"label": d.label, "overrides": d.overrides} for d in days],
        "written_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "runs": [portable(results[s.out]) for s in runs if s.out in results],
    }
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=1, default=str))
    tmp.replace(path)


# --------------------------------------------------------------------------- comparison
def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.0f}" if abs(v) >= 10 ** (digits - 1) else f"{v:.{digits}g}"
    return str(v)


def _spread(values: list[float]) -> str:
    """``median [min-max]`` (one value: the value)."""
    vals = [v for v in values if v is not None]
    if not vals:
        return "-"
    if len(vals) == 1:
        return _fmt(vals[0])
    arr = np.asarray(vals, float)
    med = float(np.median(arr))
    if all(float(v).is_integer() for v in vals) and med.is_integer():
        med = int(med)
    lo, hi = arr.min(), arr.max()
    as_int = all(float(v).is_integer() for v in vals)
    lo, hi = (int(lo), int(hi)) if as_int else (float(lo), float(hi))
    return f"{_fmt(med)} [{_fmt(lo)}-{_fmt(hi)}]"


def _by_pair(summary: dict[str, Any]) -> dict[tuple[str, int], dict[str, dict[str, Any]]]:
    """``{(day, seed): {case: quantities}}`` of the completed runs."""
    pairs: dict[tuple[str, int], dict[str, dict[str, Any]]] = {}
    for r in summary["runs"]:
        if "quantities" in r:
            pairs.setdefault((r["day"], r["seed"]), {})[r["case"]] = r["quantities"]
    return pairs


#: The paper's effects: name, the cases it needs, the test on one (day, seed) pair and the
#: quantity it compares (for the spread), as (test, ratio) of the pair's quantities.
def _effects() -> list[tuple[str, tuple[str, ...], Any]]:
    def ratio(a, b):
        return None if not b else a / b

    return [
        (
            "Case 3 needs at most half of Case 2's tap operations (paper 15 -> 4)",
            ("case2", "case3"),
            lambda q: (
                (None, None)
                if not q["case2"]["taps"]
                else (
                    q["case3"]["taps"] <= 0.5 * q["case2"]["taps"],
                    ratio(q["case3"]["taps"], q["case2"]["taps"]),
                )
            ),
            "taps Case 3 / Case 2",
        ),
        (
            "Case 4's excursion at bus 33 is at most half of Case 1's (paper 1.48 -> 0.40, -73 %)",
            ("case1", "case4"),
            lambda q: (
                (None, None)
                if not q["case1"]["excursion_pu_min"]
                else (
                    q["case4"]["excursion_pu_min"] <= 0.5 * q["case1"]["excursion_pu_min"],
                    ratio(q["case4"]["excursion_pu_min"], q["case1"]["excursion_pu_min"]),
                )
            ),
            "excursion Case 4 / Case 1",
        ),
        (
            "Case 5's excursion at bus 33 is at most a tenth of Case 1's (paper 1.48 -> 0.0088)",
            ("case1", "case5"),
            lambda q: (
                (None, None)
                if not q["case1"]["excursion_pu_min"]
                else (
                    q["case5"]["excursion_pu_min"] <= 0.1 * q["case1"]["excursion_pu_min"],
                    ratio(q["case5"]["excursion_pu_min"], q["case1"]["excursion_pu_min"]),
                )
            ),
            "excursion Case 5 / Case 1",
        ),
        (
            "HVAC cycles rise modestly with load support, by 0-25 % from Case 2 to Case 3 "
            "(paper 44 -> 49 per unit, +11 %)",
            ("case2", "case3"),
            lambda q: (
                (None, None)
                if not q["case2"]["cycles_total"]
                else (
                    1.0 <= q["case3"]["cycles_total"] / q["case2"]["cycles_total"] <= 1.25,
                    q["case3"]["cycles_total"] / q["case2"]["cycles_total"],
                )
            ),
            "cycles Case 3 / Case 2",
        ),
        (
            "Zones stay within 0.3 °C of the band in Cases 2 and 3 (paper: both < 0.3 °C)",
            ("case2", "case3"),
            lambda q: (
                max(q["case2"]["zone_exc_c"], q["case3"]["zone_exc_c"]) <= 0.3,
                max(q["case2"]["zone_exc_c"], q["case3"]["zone_exc_c"]),
            ),
            "largest zone excursion of Cases 2-3 [°C]",
        ),
        (
            "Case 4 raises the lowest bus-33 voltage above Case 1's (paper 0.93 -> 0.94 p.u.)",
            ("case1", "case4"),
            lambda q: (
                q["case4"]["min_v33_pu"] > q["case1"]["min_v33_pu"],
                q["case4"]["min_v33_pu"] - q["case1"]["min_v33_pu"],
            ),
            "lowest voltage Case 4 - Case 1 [p.u.]",
        ),
        (
            "No unit is ever switched against its band (Cases 3-5)",
            ("case3", "case4", "case5"),
            lambda q: (
                all(q[c]["against_band"] == 0 for c in ("case3", "case4", "case5")),
                sum(q[c]["against_band"] for c in ("case3", "case4", "case5")),
            ),
            "switchings against the band",
        ),
    ]


def effect_results(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """For every effect: in how many (day, seed) pairs it holds, and the spread of its ratio."""
    pairs = _by_pair(summary)
    out = []
    for name, need, test, what in _effects():
        holds, values, n = 0, [], 0
        for q in pairs.values():
            if not all(c in q for c in need):
                continue
            ok, value = test(q)
            if ok is None:
                continue
            n += 1
            holds += bool(ok)
            values.append(value)
        out.append({"effect": name, "holds": holds, "of": n, "measure": what,
                    "spread": _spread(values) if values else "-"})  # fmt: skip
    return out


def _dips(q: dict[str, Any]) -> float:
    """The minute-scale part of a run's bus-33 excursion: total minus the hourly mean's."""
    return q["excursion_pu_min"] - q["excursion_sustained_pu_min"]


#: What Case 4 does to Case 1's excursion, taken apart (one value per (day, seed) pair).
DIAGNOSTICS = (
    ("Case 4 / Case 1, minute-scale part of the excursion (total minus sustained)",
     lambda q: _dips(q["case4"]) / _dips(q["case1"]) if _dips(q["case1"]) > 0 else None),
    ("Case 4 / Case 1, sustained part (excursion of the hourly mean)",
     lambda q: q["case4"]["excursion_sustained_pu_min"] / q["case1"]["excursion_sustained_pu_min"]
     if q["case1"]["excursion_sustained_pu_min"] > 0 else None),
    ("Case 1's sustained share of its excursion",
     lambda q: q["case1"]["excursion_sustained_pu_min"] / q["case1"]["excursion_pu_min"]
     if q["case1"]["excursion_pu_min"] > 0 else None),
    ("Case 4 - Case 1, HVAC electricity per house [kWh]",
     lambda q: q["case4"]["hvac_kwh_per_house"] - q["case1"]["hvac_kwh_per_house"]),
    ("Case 4 - Case 1, HVAC cycles per unit",
     lambda q: q["case4"]["cycles_per_unit"] - q["case1"]["cycles_per_unit"]),
)  # fmt: skip


#: Name of the first :data:`TAP_DIAGNOSTICS` line (the sensitivity table shows counts instead).
TAP_EXHAUSTED_SHARE = (
    "Case 3 tap moves after a minute with the flexibility in the needed "
    "direction exhausted (share of the moves)"
)

#: What stood behind Case 3's tap moves (one value per (day, seed) pair with a move).
TAP_DIAGNOSTICS = (
    (TAP_EXHAUSTED_SHARE,
     lambda q: q["case3"]["tap_moves_exhausted"] / q["case3"]["tap_move_minutes"]
     if q["case3"].get("tap_move_minutes") else None),
    ("Case 3, flexibility procured / usable in the minute before a move (mean over moves)",
     lambda q: q["case3"].get("procured_share_before_move")),
    ("Case 3, bus-6 voltage outside the band in the minute before a move (median) [p.u.]",
     lambda q: q["case3"].get("gap_before_move_pu")),
)  # fmt: skip


def _use_lines() -> tuple:
    """How Cases 3-5 used their flexibility, per direction and group (:func:`flexibility_use`):
    one value per (day, seed) pair."""
    lines = []
    for case in ("case3", "case4", "case5"):
        for side, what in (("down", "ramp-down"), ("up", "ramp-up")):
            n = case[-1]
            lines += [
                (f"Case {n}, minutes {what} was called",
                 lambda q, c=case, d=side: q[c].get(f"called_{d}_min")),
                (f"Case {n}, minutes {what} was exhausted (reported)",
                 lambda q, c=case, d=side: q[c].get(f"exhausted_{d}_min")),
                (f"Case {n}, {what}: HVAC procured / usable (mean over the minutes called)",
                 lambda q, c=case, d=side: q[c].get(f"hvac_share_{d}")),
                (f"Case {n}, {what}: DHW procured / available (mean over the minutes called)",
                 lambda q, c=case, d=side: q[c].get(f"dhw_share_{d}")),
            ]  # fmt: skip
    return tuple(lines)


#: How the controlled cases used their flexibility (:func:`_use_lines`).
USE_DIAGNOSTICS = _use_lines()


def tap_totals(summary: dict[str, Any]) -> dict[str, int]:
    """Case 3's tap moves over every run: all, after exhausted flexibility, by the backstop,
    after a minute in band."""
    runs = [r["quantities"] for r in summary["runs"] if r["case"] == "case3" and "quantities" in r]
    keys = ("tap_move_minutes", "tap_moves_exhausted", "tap_moves_backstop",
            "tap_moves_band_before")  # fmt: skip
    return {k: sum(int(q.get(k) or 0) for q in runs) for k in keys}


def diagnostic_results(
    summary: dict[str, Any], lines: tuple = DIAGNOSTICS, need: tuple[str, ...] = ("case1", "case4")
) -> list[tuple[str, str, int]]:
    """``(name, median [min-max], pairs)`` of every line of ``lines`` (default
    :data:`DIAGNOSTICS`) over the (day, seed) pairs holding the cases ``need``."""
    pairs = [q for q in _by_pair(summary).values() if set(need) <= set(q)]
    out = []
    for name, f in lines:
        try:
            values = [v for v in (f(q) for q in pairs) if v is not None]
        except KeyError:  # a summary written before a quantity existed
            values = []
        if values:
            out.append((name, _spread(values), len(values)))
    return out


def side_by_side_markdown(
    summaries: list[tuple[str, dict[str, Any]]], title: str, command: str | None = None
) -> str:
    """Ensembles side by side (e.g. the same cases on two house engines): each on the (day,
    seed) pairs they all completed, the paper's effects counted per ensemble, then every
    quantity of :data:`QUANTITIES` per case and ensemble (median [min-max])."""
    pairs = None
    for _, sm in summaries:
        have = set(_by_pair(sm))
        pairs = have if pairs is None else pairs & have
    pairs = pairs or set()
    subset = []
    for label, sm in summaries:
        runs = [r for r in sm["runs"] if (r["day"], r["seed"]) in pairs]
        subset.append((label, {**sm, "runs": runs}))
    days = sorted({d for d, _ in pairs})
    seeds = sorted({s for _, s in pairs})
    labels = [label for label, _ in subset]
    lines = [f"# {title}", "",
             f"Made by `{command}`." if command else "",
             f"{len(pairs)} (day, seed) pairs: seeds {', '.join(map(str, seeds))} x weather "
             f"days {', '.join(days)}; every ensemble on the same pairs, each run's houses scaled "
             "so that its own Case 1 peaks at the same share of the feeder (`--peak-share`).",
             "", "## The paper's effects, run by run", "",
             "| effect | " + " | ".join(f"{x}: holds in | {x}: measure" for x in labels) + " |",
             "| --- |" + " --- | --- |" * len(labels)]  # fmt: skip
    results = [effect_results(sm) for _, sm in subset]
    for i, e in enumerate(results[0]):
        cells = []
        for res in results:
            r = res[i]
            cells += [f"{r['holds']} of {r['of']}" if r["of"] else "-", f"{r['spread']}"]
        lines.append(f"| {e['effect']} ({e['measure']}) | " + " | ".join(cells) + " |")
    cases = [c for c in CASES if any(r["case"] == c for _, sm in subset for r in sm["runs"])]
    lines += ["", "## The cases", "", "Each cell: median [min-max] over the pairs.", "",
              "| quantity | case | " + " | ".join(labels) + " |",
              "| --- | --- |" + " --- |" * len(labels)]  # fmt: skip
    for key, text in QUANTITIES:
        for case in cases:
            cells = []
            for _, sm in subset:
                vals = [r["quantities"].get(key) for r in sm["runs"]
                        if r["case"] == case and "quantities" in r]  # fmt: skip
                cells.append(_spread(vals))
            if all(c in ("-", "0", "0 [0-0]") for c in cells):
                continue
            lines.append(f"| {text} | {case} | " + " | ".join(cells) + " |")
    return "\n".join(x for x in lines) + "\n"


def comparison_markdown(summary: dict[str, Any], command: str | None = None) -> str:
    """The comparison table (median [min-max] over the runs, paper in brackets) and the
    paper's effects, counted over the (day, seed) pairs."""
    cases = [c for c in summary["cases"] if any(r["case"] == c for r in summary["runs"])]
    ok = [r for r in summary["runs"] if "quantities" in r]
    failed = [r for r in summary["runs"] if "error" in r]
    pairs = _by_pair(summary)
    days = [d["label"] for d in summary["days"]]
    setups = sorted({(r["quantities"].get("n_houses"), r["quantities"].get("minutes"))
                     for r in ok})  # fmt: skip
    # The paper's figures are of 100 houses over a whole day: beside anything else they mislead.
    as_paper = all(s == PAPER_SETUP for s in setups)
    if as_paper:
        how = ["Each cell: median [min-max] over the runs, the paper's value in brackets; "
               "cases per",
               "Table 1 of the paper. Figures of the first day and seed in "
               "`figures/`."]  # fmt: skip
    else:
        seen = ", ".join(f"{n} houses over {m} minutes" for n, m in setups)
        how = [f"Each cell: median [min-max] over the runs ({seen}); cases per Table 1 of the",
               "paper. **The paper's values are not shown: they are of 100 houses over a day**",
               f"({PAPER_SETUP[1]} minutes), and counts, energies and excursions of another "
               "set-up do not compare with them;",
               "the effects below are tested on these runs, not on the paper's set-up. Figures "
               "of the first day and seed in `figures/`."]  # fmt: skip
    lines = [
        "# The paper's five cases, reproduced" if as_paper else "# The paper's five cases",
        "",
        f"Made by `pvcosim {command}`." if command else "Made by `pvcosim cases`.",
        f"{len(ok)} runs: cases {', '.join(cases)} x seeds "
        f"{', '.join(map(str, summary['seeds']))} x weather days {', '.join(days)} "
        f"({len(pairs)} (day, seed) pairs).",
        *how,
        "",
        "| quantity | " + " | ".join(cases) + " |",
        "| --- |" + " --- |" * len(cases),
    ]
    for key, label in QUANTITIES:
        cells = []
        for case in cases:
            vals = [r["quantities"].get(key) for r in ok if r["case"] == case]
            cell = _spread(vals)
            paper = PAPER.get(case, {}).get(key) if as_paper else None
            cells.append(cell + (f" ({paper})" if paper is not None else ""))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "## The paper's effects, run by run", ""]
    lines += ["| effect | holds in | measure: median [min-max] |", "| --- | --- | --- |"]
    for e in effect_results(summary):
        if e["of"]:
            lines.append(f"| {e['effect']} | {e['holds']} of {e['of']} | {e['measure']}: "
                         f"{e['spread']} |")  # fmt: skip
    t = tap_totals(summary)
    sections = (
        ("Case 4 taken apart", diagnostic_results(summary),
         ["The sustained part of an excursion is the excursion of the bus-33 voltage's",
          "60-minute centred mean; the rest is minute-scale dips around it."]),
        ("Case 3's tap moves taken apart", diagnostic_results(summary, TAP_DIAGNOSTICS, ("case3",)),
         ["A tap moves at minute k after bus 6 has been out of band since k-1; the",
          "controller saw that voltage at k-1 and its commands act at k. A raised tap needed",
          "ramp-down flexibility, a lowered one ramp-up. Over all runs:",
          f"{t['tap_move_minutes']} moves, {t['tap_moves_exhausted']} of them after a "
          "minute in which the controller reported the flexibility in the needed direction "
          f"exhausted (after every mask), {t['tap_moves_backstop']} by the regulator's "
          f"backstop (`grid.svr.wait_max_s`), {t['tap_moves_band_before']} after a minute "
          "inside the band."]),
        ("Flexibility used, after every mask, per group",
         diagnostic_results(summary, USE_DIAGNOSTICS, ("case3", "case4", "case5")),
         ["Per direction, over the minutes the controller called it (procured some or",
          "reported it exhausted): HVAC against what the strategy could use (its ramp group",
          "less the lock-outs, the units at or past a bound and, where on, the comfort",
          "guard), DHW against its ramp group."]),
    )  # fmt: skip
    for title, rows, intro in sections:
        if rows:
            lines += ["", f"## {title}", "", *intro, "",
                      "| quantity | median [min-max] | pairs |", "| --- | --- | --- |"]  # fmt: skip
            lines += [f"| {name} | {spread} | {n} |" for name, spread, n in rows]
    if len(days) > 1:
        lines += ["", "## Per weather day", "", "| effect | " + " | ".join(days) + " |",
                  "| --- |" + " --- |" * len(days)]  # fmt: skip
        per_day = {d: effect_results({"runs": [r for r in ok if r["day"] == d]}) for d in days}
        for i, e in enumerate(effect_results(summary)):
            if e["of"]:
                cells = [f"{per_day[d][i]['holds']} of {per_day[d][i]['of']}" for d in days]
                lines.append(f"| {e['effect'].split(' (')[0]} | " + " | ".join(cells) + " |")
    if failed:
        lines += ["", "## Failed runs", ""]
        for r in failed:
            last = r["error"].strip().splitlines()[-1] if r["error"].strip() else "?"
            lines.append(f"- {r['case']}, seed {r['seed']}, {r['day']}: {last}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- figures
def draw_figures(
    out: Path, summary: dict[str, Any], formats: tuple[str, ...] = ("png",)
) -> list[Path]:
    """The paper's figures of the first day and seed, and the ensemble's spread.

    Parameters
    ----------
    out : Path
        The study's folder (its ``summary.json``'s ``dir`` are relative to it).
    summary : dict
        The study's summary (``summary.json``).
    formats : iterable of str
        Of :data:`pvcosim.report.FORMATS`: ``png`` (200 dpi), ``svg``, ``pdf``.

    Returns
    -------
    list of Path
        Every file written.
    """
    from pvcosim.report import make_report

    ok = [r for r in summary["runs"] if "quantities" in r]
    if not ok:
        return []
    first = (summary["days"][0]["label"], summary["seeds"][0])
    base = {r["case"]: out / r["dir"] for r in ok if (r["day"], r["seed"]) == first}
    paths = []
    for d in base.values():
        paths += make_report(d, formats=formats)
    paths += compare_figures(base, out / "figures", formats)
    if len(ok) > len(base):
        paths += ensemble_figure(summary, out / "figures" / "ensemble.png", formats)
    return paths


def ensemble_figure(
    summary: dict[str, Any], path: Path, formats: tuple[str, ...] = ("png",)
) -> list[Path]:
    """Every run's headline quantities by case, one marker per run, coloured by day.

    Parameters
    ----------
    summary : dict
        The study's summary (``summary.json``).
    path : Path
        The file to write (its suffix replaced by each format's).
    formats : iterable of str
        Of :data:`pvcosim.report.FORMATS`.

    Returns
    -------
    list of Path
        The files written.
    """
    from pvcosim.report import legend_below, pyplot, save_figure

    plt = pyplot()
    ok = [r for r in summary["runs"] if "quantities" in r]
    days = [d["label"] for d in summary["days"]]
    cases = summary["cases"]
    panels = [("excursion_pu_min", "ANSI excursion at bus 33 (p.u.·min)",
               ("case1", "case4", "case5")),
              ("taps", "SVR tap operations", ("case2", "case3")),
              ("cycles_per_unit", "HVAC cycles per unit", cases),
              ("zone_exc_c", "largest zone excursion (°C)", cases)]  # fmt: skip
    fig, axes = plt.subplots(1, len(panels), figsize=(10.0, 3.4))
    for ax, (key, label, which) in zip(axes, panels, strict=True):
        which = [c for c in which if c in cases]
        for j, day in enumerate(days):
            for i, case in enumerate(which):
                vals = [r["quantities"][key] for r in ok if r["case"] == case and r["day"] == day]
                vals = [v for v in vals if v is not None]
                x = i + (j - (len(days) - 1) / 2) * 0.18 + np.linspace(-0.04, 0.04, len(vals))
                ax.plot(x, vals, "o", ms=3.5, color=f"C{j}", alpha=0.85,
                        label=f"weather day {day}" if i == 0 else None)  # fmt: skip
        ax.set_xticks(range(len(which)), [f"Case {c[-1]}" for c in which])
        ax.set_xlim(-0.6, len(which) - 0.4)
        ax.set_xlabel("case")
        ax.set_title(label, fontsize=9)
        ax.grid(False, axis="x")
    legend_below(fig, axes[:1], ncol=len(days))
    fig.suptitle(f"{len(summary['seeds'])} seeds × {len(days)} weather days: one marker per run")
    return save_figure(fig, path, formats)


def compare_figures(
    dirs: dict[str, Path], figs: Path, formats: tuple[str, ...] = ("png",)
) -> list[Path]:
    """Cross-case figures of one (day, seed): Figs. 10, 11, 14, 16/19.

    Parameters
    ----------
    dirs : dict of str to Path
        Each case's results folder (``{"case1": ..., ...}``).
    figs : Path
        Where to write.
    formats : iterable of str
        Of :data:`pvcosim.report.FORMATS`.

    Returns
    -------
    list of Path
        Every file written.
    """
    from pvcosim.report import (
        CASE_COLORS,
        ansi_lines,
        band_span,
        legend_below,
        pyplot,
        save_figure,
        svr_band,
        time_axis,
    )

    plt = pyplot()
    figs.mkdir(parents=True, exist_ok=True)
    paths = []
    have = {c: d for c, d in dirs.items() if (d / "bus.parquet").exists()}
    pair = [c for c in ("case2", "case3") if c in have]
    if len(pair) == 2:
        start, span = _case_times(have, pair)
        note = _aborted_cases(have, pair)
        fig, ax = plt.subplots(figsize=(7.0, 3.4))
        band_span(ax, svr_band(_scenario(have["case3"])))
        for c in pair:
            v = _bus_v(have[c], 6)
            ax.plot(_at(start, v.index), v, lw=0.8, color=CASE_COLORS[c], label=_case_label(c))
        ax.set_ylabel("bus 6 voltage (p.u.)")
        ax.set_title("Bus 6 voltage with and without load support (cf. paper Fig. 10)")
        time_axis(ax, *span)
        legend_below(fig, [ax])
        paths += save_figure(fig, figs / "fig10_bus6_case2_case3.png", formats, note)

        fig, ax = plt.subplots(figsize=(7.0, 3.0))
        for c in pair:
            sy = pd.read_parquet(have[c] / "system.parquet", columns=["minute", "tap"])
            ax.step(_at(start, sy.minute), sy.tap, where="post", color=CASE_COLORS[c],
                    label=_case_label(c))  # fmt: skip
        from matplotlib.ticker import MaxNLocator

        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel("SVR tap position")
        ax.set_title("SVR tap positions (cf. paper Fig. 11)")
        time_axis(ax, *span)
        legend_below(fig, [ax])
        paths += save_figure(fig, figs / "fig11_taps_case2_case3.png", formats, note)

        fig, ax = plt.subplots(figsize=(7.0, 3.0))
        for c in pair:
            h = pd.read_parquet(have[c] / "house.parquet", columns=["minute", "house", "hvac_on"])
            wide = h.pivot(index="house", columns="minute", values="hvac_on")
            on = wide.to_numpy().astype(bool)
            starts = on & ~np.concatenate([np.zeros((on.shape[0], 1), bool), on[:, :-1]], 1)
            ax.plot(_at(start, wide.columns), np.cumsum(starts.sum(axis=0)), color=CASE_COLORS[c],
                    label=_case_label(c))  # fmt: skip
        ax.set_ylim(bottom=0)
        ax.set_ylabel("cumulative HVAC cycles\n(all houses)")
        ax.set_title("Total cumulative HVAC cycles (cf. paper Fig. 14)")
        time_axis(ax, *span)
        legend_below(fig, [ax])
        paths += save_figure(fig, figs / "fig14_cycles_case2_case3.png", formats, note)
    trio = [c for c in ("case1", "case4", "case5") if c in have]
    if trio:
        start, span = _case_times(have, trio)
        fig, ax = plt.subplots(figsize=(7.0, 3.4))
        for c in trio:
            v = _bus_v(have[c], 33)
            ax.plot(_at(start, v.index), v, lw=0.8, color=CASE_COLORS[c], label=_case_label(c))
        ansi_lines(ax)
        ax.set_ylabel("bus 33 voltage (p.u.)")
        ax.set_title("Bus 33 voltage (cf. paper Figs. 16 and 19)")
        time_axis(ax, *span)
        legend_below(fig, [ax], ncol=4)
        note = _aborted_cases(have, trio)
        paths += save_figure(fig, figs / "fig16_bus33_cases.png", formats, note)
    return paths


#: What each case is (paper Table 1), for the legends of the cross-case figures.
_CASE_NAMES = {
    "case1": "no SVR, no load control",
    "case2": "SVR only",
    "case3": "SVR and building voltage support at bus 6",
    "case4": "building voltage support at bus 33, no SVR",
    "case5": "as Case 4, with setpoint reset",
}


def _case_label(case: str) -> str:
    name = _CASE_NAMES.get(case)
    return f"Case {case[-1]}" + (f" ({name})" if name else "")


def _scenario(d: Path) -> dict[str, Any]:
    return json.loads((d / "manifest.json").read_text())["scenario"]


def _at(start: pd.Timestamp, minutes) -> pd.DatetimeIndex:
    from pvcosim.report import times

    return times(start, minutes)


def _case_times(have: dict[str, Path], cases: list[str]):
    """(minute 0's local time, (first, last) of the x axis) of the cases' runs (one day)."""
    from pvcosim.report import day_span, run_start

    start = run_start(have[cases[0]])
    s = pd.read_parquet(have[cases[0]] / "system.parquet", columns=["minute"])
    step_s = int(_scenario(have[cases[0]])["run"].get("step_s", 60))
    return start, day_span(start, pd.Index(s["minute"]), step_s)


def _aborted_cases(have: dict[str, Path], cases: list[str]) -> str | None:
    """The "aborted at minute k" of every aborted run among ``cases``, one line each."""
    from pvcosim.report import aborted_note

    notes = [f"Case {c[-1]}: {n}" for c in cases if (n := aborted_note(have[c]))]
    return "\n".join(notes) or None
