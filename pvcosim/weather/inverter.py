"""Smart inverter functions of IEEE 1547-2018 acting on the PV's output: volt-var, volt-watt,
constant power factor, curtailment and the inverter's apparent-power limit.

All functions are pure and vectorised over arrays of inverters (one a bus): ``v_pu``,
``p_kw`` and the ratings broadcast by the usual numpy rules. :func:`inverter_step` combines
them for one step of a run in one of :data:`INVERTER_MODES`, carrying the state of the
open-loop response (:func:`response_lag`) from step to step.

Signs: ``p_pv_kw`` is generation, positive (as :mod:`pvcosim.weather.pv` gives it);
``q_pv_kvar`` is the reactive power the inverter **injects**, positive when capacitive (it
raises the local voltage). Volt-var at high voltage gives a negative ``q_pv_kvar``
(absorption). The power flow takes the bus's net load ``p_load - p_pv``, ``q_load - q_pv``.
Curve ordinates are fractions: volt-var Q of the inverter's kVA rating ``s_rated_kva``
(IEEE 1547-2018 states Q "in % of nameplate apparent power rating"), volt-watt P of the PV's
rated active power ``rated_kw`` (its nameplate).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "CATEGORIES",
    "INVERTER_MODES",
    "VOLTAGE_MODES",
    "PRIORITIES",
    "POWER_FACTOR_SENSES",
    "VOLT_VAR_POINTS",
    "VOLT_VAR_RESPONSE_S",
    "VOLT_WATT_POINTS",
    "VOLT_WATT_RESPONSE_S",
    "InverterSettings",
    "InverterState",
    "apparent_power_limit",
    "commanded_settings",
    "constant_pf_q_kvar",
    "curtail_p_kw",
    "curve_problems",
    "inverter_step",
    "lag_factor",
    "response_lag",
    "volt_var_q_frac",
    "volt_watt_p_frac",
]

#: The normal operating performance categories of IEEE 1547-2018 (clause 5.2).
CATEGORIES = ("A", "B")

#: IEEE 1547-2018 Table 8, default volt-var settings: ``(V1, V2, V3, V4)`` [p.u. of V_N] and
#: ``(Q1, Q2, Q3, Q4)`` [fraction of the nameplate apparent power rating, injection positive],
#: with V_ref = V_N = 1.0 p.u.
VOLT_VAR_POINTS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "A": ((0.90, 1.00, 1.00, 1.10), (0.25, 0.0, 0.0, -0.25)),
    "B": ((0.92, 0.98, 1.02, 1.08), (0.44, 0.0, 0.0, -0.44)),
}
#: IEEE 1547-2018 Table 8, default open-loop response time of volt-var [s].
VOLT_VAR_RESPONSE_S = {"A": 10.0, "B": 5.0}

#: IEEE 1547-2018 Table 10, default volt-watt settings (the same for both categories):
#: ``(V1, V2)`` [p.u.] and ``(P1, P2)`` [fraction of the rated active power]. P2 is "the lesser
#: of 0.2 P_rated or P_min" for a DER that can only generate; with the PV inverter's minimum
#: output P_min taken as 0 (an assumption, docs/weather_pv.md), P2 = 0.
VOLT_WATT_POINTS: tuple[tuple[float, ...], tuple[float, ...]] = ((1.06, 1.10), (1.0, 0.0))
#: IEEE 1547-2018 Table 10, default open-loop response time of volt-watt [s].
VOLT_WATT_RESPONSE_S = 10.0

#: The inverter's modes: ``"unity"`` (the paper's PV: unity power factor, no inverter limit),
#: ``"constant_pf"``, ``"volt_var"``, ``"volt_watt"``, ``"volt_var_volt_watt"``.
INVERTER_MODES = ("unity", "constant_pf", "volt_var", "volt_watt", "volt_var_volt_watt")
#: The modes that act on the local voltage (their names start with ``volt_``;
#: :mod:`pvcosim.interfaces` relies on that to give the PV the grid's voltages).
VOLTAGE_MODES = tuple(m for m in INVERTER_MODES if m.startswith("volt_"))
#: What the apparent-power limit keeps: ``"reactive"`` (Q kept, P cut) or ``"active"``.
PRIORITIES = ("reactive", "active")
#: The side of a constant power factor: ``"absorbing"`` (inductive, lowers the voltage) or
#: ``"injecting"`` (capacitive).
POWER_FACTOR_SENSES = ("absorbing", "injecting")


def curve_problems(
    name: str,
    v_points: Sequence[Any],
    y_points: Sequence[Any],
    y_range: tuple[float, float],
    v_range: tuple[float, float] = (0.5, 1.5),
) -> list[str]:
    """Every problem of a piecewise-linear curve's points, each naming ``name``.

    Parameters
    ----------
    name : str
        What the points are called in the messages, e.g. ``"pv.inverter.volt_var"``.
    v_points, y_points : sequence
        The abscissae [p.u.] and ordinates [fraction] of the curve.
    y_range : (float, float)
        The range every ordinate must lie in (``(-1, 1)`` for Q, ``(0, 1)`` for P).
    v_range : (float, float), default (0.5, 1.5)
        The range every abscissa must lie in [p.u.].

    Returns
    -------
    list of str
        Empty for a usable curve: at least two points, as many of each, every one a finite
        number within its range, the voltages non-decreasing, two points of one voltage of
        one ordinate (no vertical step), and the ordinates non-increasing with the voltage
        (a curve that raised Q or P with the voltage would be positive feedback).

    Examples
    --------
    >>> from pvcosim.weather.inverter import curve_problems
    >>> curve_problems("vv", [0.92, 0.98, 1.02, 1.08], [0.44, 0.0, 0.0, -0.44], (-1.0, 1.0))
    []
    >>> curve_problems("vv", [1.0, 0.9], [0.5], (-1.0, 1.0))
    ['vv: 2 voltages but 1 values (give one of each per point)']
    """
    v_list, y_list = list(v_points), list(y_points)
    if len(v_list) != len(y_list):
        return [
            f"{name}: {len(v_list)} voltages but {len(y_list)} values (give one of each per point)"
        ]
    if len(v_list) < 2:
        return [f"{name}: at least 2 points, got {len(v_list)}"]

    def number(x: Any) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)

    errors = []
    for what, xs, (lo, hi) in (("voltage", v_list, v_range), ("value", y_list, y_range)):
        bad = [x for x in xs if not number(x)]
        if bad:
            errors.append(f"{name}: every {what} must be a finite number, got {bad[0]!r}")
        elif out := [x for x in xs if not lo <= x <= hi]:
            errors.append(f"{name}: every {what} must be in [{lo:g}, {hi:g}], got {out[0]!r}")
    if errors:
        return errors
    for i in range(1, len(v_list)):
        (v0, y0), (v1, y1) = (v_list[i - 1], y_list[i - 1]), (v_list[i], y_list[i])
        if v1 < v0:
            errors.append(f"{name}: the voltages must not decrease, got {v0:g} then {v1:g}")
        elif v1 == v0 and y1 != y0:
            errors.append(f"{name}: two values ({y0:g}, {y1:g}) at one voltage {v0:g}")
        elif y1 > y0:
            errors.append(
                f"{name}: the values must not rise with the voltage, got {y0:g} at {v0:g} then "
                f"{y1:g} at {v1:g} (positive feedback)"
            )
    return errors


def _curve(v_pu: ArrayLike, v_points: Sequence[float], y_points: Sequence[float]) -> np.ndarray:
    """Piecewise-linear interpolation, the end values held beyond the ends."""
    xs = np.asarray(v_points, dtype=np.float64)
    ys = np.asarray(y_points, dtype=np.float64)
    keep = np.ones(len(xs), dtype=bool)
    keep[1:] = xs[1:] != xs[:-1]  # a repeated point (Category A's V2 = V3) adds nothing
    return np.interp(np.asarray(v_pu, dtype=np.float64), xs[keep], ys[keep])


def volt_var_q_frac(
    v_pu: ArrayLike,
    v_points: Sequence[float] = VOLT_VAR_POINTS["B"][0],
    q_points: Sequence[float] = VOLT_VAR_POINTS["B"][1],
) -> np.ndarray:
    r"""Volt-var: the reactive power a voltage calls for, as a fraction of the kVA rating.

    Parameters
    ----------
    v_pu : array_like
        Local voltage [p.u.].
    v_points, q_points : sequence of float
        The curve's points: voltages [p.u.], non-decreasing, and reactive powers [fraction of
        the inverter's nameplate apparent power rating, injection positive]; default the
        Category B curve of IEEE 1547-2018 Table 8 (:data:`VOLT_VAR_POINTS`).

    Returns
    -------
    numpy.ndarray
        :math:`Q/S_{rated}` [-], the shape of ``v_pu``: positive (injection) below the dead
        band, negative (absorption) above it.

    Notes
    -----
    Linear between the points and held at the end values beyond them [1]_:

    .. math::

        \frac{Q}{S_{rated}} = Q_i + (Q_{i+1} - Q_i)\,\frac{V - V_i}{V_{i+1} - V_i}, \quad
        V_i \le V \le V_{i+1};\qquad Q_1 \text{ below } V_1,\ Q_n \text{ above } V_n

    References
    ----------
    .. [1] IEEE Std 1547-2018, clause 5.3.3 and Table 8 (voltage-reactive power mode, default
       settings); the same points as Characteristic 1 of IEEE Std 1547.1-2020, Table 25.

    Examples
    --------
    Category B: the dead band, half-way down the slope, beyond the end:

    >>> from pvcosim.weather.inverter import volt_var_q_frac
    >>> volt_var_q_frac([1.0, 1.05, 1.12, 0.95]).round(6).tolist()
    [0.0, -0.22, -0.44, 0.22]
    """
    return _curve(v_pu, v_points, q_points)


def volt_watt_p_frac(
    v_pu: ArrayLike,
    v_points: Sequence[float] = VOLT_WATT_POINTS[0],
    p_points: Sequence[float] = VOLT_WATT_POINTS[1],
) -> np.ndarray:
    r"""Volt-watt: the cap on active power a voltage calls for, a fraction of the rated power.

    Parameters
    ----------
    v_pu : array_like
        Local voltage [p.u.].
    v_points, p_points : sequence of float
        The curve's points: voltages [p.u.], non-decreasing, and active power caps [fraction
        of the PV's rated power]; default IEEE 1547-2018 Table 10 with P2 = 0
        (:data:`VOLT_WATT_POINTS`).

    Returns
    -------
    numpy.ndarray
        :math:`P_{max}/P_{rated}` [-], the shape of ``v_pu``.

    Notes
    -----
    .. math::

        \frac{P_{max}}{P_{rated}} = 1 \ (V \le V_1), \qquad
        P_1 + (P_2 - P_1)\,\frac{V - V_1}{V_2 - V_1} \ (V_1 < V < V_2), \qquad
        P_2 \ (V \ge V_2)

    References
    ----------
    .. [1] IEEE Std 1547-2018, clause 5.4.2 and Table 10 (voltage-active power mode, default
       settings: V1 = 1.06 p.u., P1 = P_rated, V2 = 1.10 p.u., P2 = the lesser of 0.2 P_rated
       and P_min, for Categories A and B alike); IEEE Std 1547.1-2020, Table 31.

    Examples
    --------
    >>> from pvcosim.weather.inverter import volt_watt_p_frac
    >>> volt_watt_p_frac([1.0, 1.06, 1.08, 1.2]).round(6).tolist()
    [1.0, 1.0, 0.5, 0.0]
    """
    return _curve(v_pu, v_points, p_points)


def constant_pf_q_kvar(p_kw: ArrayLike, power_factor: float, absorbing: bool = True) -> np.ndarray:
    r"""Constant power factor: the reactive power that goes with an active power.

    Parameters
    ----------
    p_kw : array_like
        Active power output [kW], generation positive.
    power_factor : float
        The power factor :math:`\cos\varphi`, in (0, 1].
    absorbing : bool, default True
        Absorb (inductive, ``q_pv_kvar < 0``, lowers the voltage) or inject.

    Returns
    -------
    numpy.ndarray
        ``q_pv_kvar`` [kvar], injection positive.

    Notes
    -----
    .. math:: Q = \mp P \tan\varphi = \mp P \frac{\sqrt{1 - \cos^2\varphi}}{\cos\varphi}

    References
    ----------
    .. [1] IEEE Std 1547-2018, clause 5.3.2 (constant power factor mode).

    Examples
    --------
    >>> from pvcosim.weather.inverter import constant_pf_q_kvar
    >>> constant_pf_q_kvar([0.0, 9.0], 0.6).round(6).tolist()
    [0.0, -12.0]
    >>> float(constant_pf_q_kvar(10.0, 1.0, absorbing=False))
    0.0
    """
    if not 0.0 < power_factor <= 1.0:
        raise ValueError(f"power_factor must be in (0, 1], got {power_factor}")
    tan_phi = math.sqrt(1.0 - power_factor * power_factor) / power_factor
    q = np.asarray(p_kw, dtype=np.float64) * tan_phi
    return 0.0 - q if absorbing else q  # 0.0 - q: no -0.0 at no output


def curtail_p_kw(p_kw: ArrayLike, rated_kw: ArrayLike, share: float) -> np.ndarray:
    r"""Curtailment: the active power capped at a share of the rated power.

    Parameters
    ----------
    p_kw : array_like
        Active power available [kW].
    rated_kw : array_like
        The PV's rated (nameplate) power [kW].
    share : float
        The cap as a fraction of the rated power, in [0, 1].

    Returns
    -------
    numpy.ndarray
        :math:`\min(P, s\,P_{rated})` [kW].

    References
    ----------
    .. [1] IEEE Std 1547-2018, clause 4.6.2 (capability to limit active power).

    Examples
    --------
    >>> from pvcosim.weather.inverter import curtail_p_kw
    >>> curtail_p_kw([2.0, 8.0], 10.0, 0.5).tolist()
    [2.0, 5.0]
    """
    return np.minimum(np.asarray(p_kw, dtype=np.float64), share * np.asarray(rated_kw, float))


def apparent_power_limit(
    p_kw: ArrayLike, q_kvar: ArrayLike, s_rated_kva: ArrayLike, priority: str = "reactive"
) -> tuple[np.ndarray, np.ndarray]:
    r"""The inverter's apparent-power limit :math:`\sqrt{P^2 + Q^2} \le S_{rated}`.

    Parameters
    ----------
    p_kw : array_like
        Active power asked for [kW], generation, non-negative.
    q_kvar : array_like
        Reactive power asked for [kvar], either sign.
    s_rated_kva : array_like
        The inverter's kVA rating [kVA].
    priority : {"reactive", "active"}
        ``"reactive"``: Q is kept (up to the rating) and P cut; ``"active"``: P is kept (up
        to the rating) and Q cut.

    Returns
    -------
    p_kw, q_kvar : numpy.ndarray
        Within the rating, the broadcast shape of the inputs.

    Notes
    -----
    Reactive priority:
    :math:`Q' = \mathrm{clip}(Q, -S, S)`, :math:`P' = \min(P, \sqrt{S^2 - Q'^2})`.
    Active priority:
    :math:`P' = \min(P, S)`, :math:`Q' = \mathrm{sign}(Q) \min(|Q|, \sqrt{S^2 - P'^2})`.
    These are OpenDSS's PVSystem priorities [1]_ (``WattPriority`` false, its default: var
    priority; true: watt priority). Under a constant power factor neither keeps the power
    factor at the limit (OpenDSS's ``PFPriority`` is not modelled).

    References
    ----------
    .. [1] OpenDSS, PVSystem element: properties ``WattPriority`` and ``PFPriority`` (EPRI;
       the dss-extensions documentation of ``PVSystem``).

    Examples
    --------
    A 10 kVA inverter asked for 9 kW and 6 kvar absorbed (10.8 kVA):

    >>> from pvcosim.weather.inverter import apparent_power_limit
    >>> [float(x) for x in apparent_power_limit(9.0, -6.0, 10.0, "reactive")]
    [8.0, -6.0]
    >>> [round(float(x), 6) for x in apparent_power_limit(9.0, -6.0, 10.0, "active")]
    [9.0, -4.358899]
    """
    p = np.asarray(p_kw, dtype=np.float64)
    q = np.asarray(q_kvar, dtype=np.float64)
    s = np.asarray(s_rated_kva, dtype=np.float64)
    if priority == "reactive":
        q = np.clip(q, -s, s)
        p = np.minimum(p, np.sqrt(np.maximum(s * s - q * q, 0.0)))
    elif priority == "active":
        p = np.minimum(p, s)
        q_max = np.sqrt(np.maximum(s * s - p * p, 0.0))
        q = np.clip(q, -q_max, q_max)
    else:
        raise ValueError(f"priority must be one of {PRIORITIES}, got {priority!r}")
    p, q = np.broadcast_arrays(p, q)
    return p.copy(), q.copy()


def lag_factor(dt_s: float, response_s: float) -> float:
    r"""The share of the remaining change a first-order lag covers in one step.

    Parameters
    ----------
    dt_s : float
        The step [s].
    response_s : float
        The open-loop response time :math:`T_{ol}` [s]: the time to 90 % of a step change;
        0: no lag (the step's target at once).

    Returns
    -------
    float
        :math:`\alpha = 1 - e^{-\Delta t/\tau} = 1 - 10^{-\Delta t / T_{ol}}`, with
        :math:`\tau = T_{ol} / \ln 10`.

    Examples
    --------
    >>> from pvcosim.weather.inverter import lag_factor
    >>> lag_factor(5.0, 5.0), lag_factor(60.0, 0.0)
    (0.9, 1.0)
    """
    if response_s < 0 or dt_s <= 0:
        raise ValueError(f"need dt_s > 0 and response_s >= 0, got {dt_s}, {response_s}")
    if response_s == 0:
        return 1.0
    return 1.0 - 10.0 ** (-dt_s / response_s)


def response_lag(
    y_prev: ArrayLike, target: ArrayLike, dt_s: float, response_s: float
) -> np.ndarray:
    r"""One step of the open-loop response: a first-order lag toward the step's target.

    Parameters
    ----------
    y_prev : array_like
        The output at the end of the step before.
    target : array_like
        What the function's curve calls for in this step (held over the step).
    dt_s : float
        The step [s].
    response_s : float
        The open-loop response time :math:`T_{ol}` [s] (IEEE 1547-2018: the time to reach
        90 % of the change after a step of the input); 0: no lag.

    Returns
    -------
    numpy.ndarray
        :math:`y_k = y_{k-1} + \alpha\,(y^*_k - y_{k-1})`, :math:`\alpha` of :func:`lag_factor`.

    Notes
    -----
    The exact solution of :math:`\tau \dot y = y^* - y` over a step with the target held,
    :math:`\tau = T_{ol}/\ln 10`, so that a step change is 90 % done after :math:`T_{ol}`
    [1]_, [2]_: after :math:`n` steps :math:`1 - 10^{-n \Delta t / T_{ol}}` of it is done,
    whatever the step (exactly 0.9 when :math:`n \Delta t = T_{ol}`).

    References
    ----------
    .. [1] IEEE Std 1547-2018, clause 3.1 (open-loop response time: the duration from a step
       change in the control signal input until the output reaches 90 % of its final change).
    .. [2] IEEE Std 1547.1-2020 test library of SunSpec, Sandia and CanmetENERGY
       (``svp_energy_lab``, ``Lib/svpelab/p1547.py``, ``calculate_open_loop_value``): the
       expected response :math:`1 - e^{-t/\tau}` with :math:`\tau = T_r / \ln 10`.

    Examples
    --------
    A unit step with a 10-s response time at 1-s steps, 10 steps on:

    >>> from pvcosim.weather.inverter import response_lag
    >>> y = 0.0
    >>> for _ in range(10):
    ...     y = response_lag(y, 1.0, 1.0, 10.0)
    >>> round(float(y), 12)
    0.9
    """
    y0 = np.asarray(y_prev, dtype=np.float64)
    return y0 + lag_factor(dt_s, response_s) * (np.asarray(target, dtype=np.float64) - y0)


@dataclass(frozen=True)
class InverterSettings:
    """The settings of every PV inverter of a run, resolved (no sentinels).

    ``mode`` one of :data:`INVERTER_MODES`; the volt-var curve (``volt_var_v_pu`` [p.u.],
    ``volt_var_q`` [fraction of the kVA rating]) and its open-loop response time
    ``volt_var_response_s`` [s]; the volt-watt curve (``volt_watt_v_pu``, ``volt_watt_p``
    [fraction of the rated power]) and ``volt_watt_response_s`` [s]; the kVA rating as a ratio
    to the PV's rated power ``kva_ratio``; ``priority`` of :data:`PRIORITIES`;
    ``power_factor`` and whether it is ``absorbing`` (mode ``"constant_pf"``); ``curtailment``,
    the cap on P as a fraction of the rated power (1.0: none), one for all or one per bus
    (after a strategy's command, :func:`commanded_settings`).
    """

    mode: str = "unity"
    volt_var_v_pu: tuple[float, ...] = VOLT_VAR_POINTS["B"][0]
    volt_var_q: tuple[float, ...] = VOLT_VAR_POINTS["B"][1]
    volt_var_response_s: float = VOLT_VAR_RESPONSE_S["B"]
    volt_watt_v_pu: tuple[float, ...] = VOLT_WATT_POINTS[0]
    volt_watt_p: tuple[float, ...] = VOLT_WATT_POINTS[1]
    volt_watt_response_s: float = VOLT_WATT_RESPONSE_S
    kva_ratio: float = 1.0
    priority: str = "reactive"
    power_factor: float = 0.95
    absorbing: bool = True
    curtailment: float | np.ndarray = 1.0  # one share, or one per bus (a strategy's)

    @classmethod
    def from_scenario(cls, cfg: Mapping[str, Any]) -> InverterSettings:
        """The settings of a validated scenario's ``pv.inverter`` table: empty point lists
        take the category's curve, negative response times the category's default."""
        cat = cfg["category"]
        vv_v, vv_q = cfg["volt_var_v_pu"], cfg["volt_var_q"]
        if not vv_v:
            vv_v, vv_q = VOLT_VAR_POINTS[cat]
        vw_v, vw_p = cfg["volt_watt_v_pu"], cfg["volt_watt_p"]
        if not vw_v:
            vw_v, vw_p = VOLT_WATT_POINTS
        vv_s, vw_s = cfg["volt_var_response_s"], cfg["volt_watt_response_s"]
        return cls(
            mode=cfg["mode"],
            volt_var_v_pu=tuple(map(float, vv_v)),
            volt_var_q=tuple(map(float, vv_q)),
            volt_var_response_s=VOLT_VAR_RESPONSE_S[cat] if vv_s < 0 else float(vv_s),
            volt_watt_v_pu=tuple(map(float, vw_v)),
            volt_watt_p=tuple(map(float, vw_p)),
            volt_watt_response_s=VOLT_WATT_RESPONSE_S if vw_s < 0 else float(vw_s),
            kva_ratio=float(cfg["kva_ratio"]),
            priority=cfg["priority"],
            power_factor=float(cfg["power_factor"]),
            absorbing=cfg["power_factor_sense"] == "absorbing",
            curtailment=float(cfg["curtailment"]),
        )


def commanded_settings(settings: InverterSettings, msg: Mapping[str, Any]) -> InverterSettings:
    """The settings after a strategy's command (a ``data/inverters`` message): each bus's
    cap where ``p_cap_pu`` is not NaN (the others keep theirs), the volt-var curve where one
    is given. The curtailment becomes one share per bus."""
    cap = np.asarray(msg["p_cap_pu"], dtype=np.float64)
    old = np.broadcast_to(np.asarray(settings.curtailment, dtype=np.float64), cap.shape)
    new = np.where(np.isnan(cap), old, cap)
    changes: dict[str, Any] = {"curtailment": new}
    if msg.get("volt_var_v_pu") is not None:
        changes["volt_var_v_pu"] = tuple(map(float, msg["volt_var_v_pu"]))
        changes["volt_var_q"] = tuple(map(float, msg["volt_var_q"]))
    return dataclasses.replace(settings, **changes)


@dataclass(frozen=True)
class InverterState:
    """What the open-loop response carries from one step to the next: the volt-var output
    ``q_frac`` [fraction of the kVA rating] and the volt-watt cap ``p_frac`` [fraction of the
    rated power], one a bus; None for a function the mode does not use."""

    q_frac: np.ndarray | None = None
    p_frac: np.ndarray | None = None


def inverter_step(
    p_avail_kw: ArrayLike,
    v_pu: ArrayLike,
    rated_kw: ArrayLike,
    settings: InverterSettings,
    dt_s: float,
    state: InverterState | None = None,
) -> tuple[np.ndarray, np.ndarray, InverterState | None]:
    r"""One step of every inverter: the active and reactive power it puts out.

    Parameters
    ----------
    p_avail_kw : array_like
        The PV's available output [kW] (:func:`pvcosim.weather.pv.pv_power_kw`).
    v_pu : array_like
        The local voltage the functions act on [p.u.] (the run gives the power flow's of the
        step before, 1.0 at the first step).
    rated_kw : array_like
        The PV's rated (nameplate) power [kW]; the kVA rating is
        ``settings.kva_ratio * rated_kw``.
    settings : InverterSettings
        The mode and its settings.
    dt_s : float
        The step [s], for the open-loop response.
    state : InverterState or None
        The response's state after the step before; None at the first step (the state then
        starts at the curves' values of ``v_pu``, as after a long time there).

    Returns
    -------
    p_pv_kw : numpy.ndarray
        Active power output [kW], generation positive.
    q_pv_kvar : numpy.ndarray
        Reactive power injected [kvar] (negative: absorbed).
    state : InverterState or None
        The state to give the next step (None for the modes without a response).

    Notes
    -----
    With :math:`P_a` available, :math:`P_r` rated, :math:`S = k P_r` the kVA rating:

    1. curtailment (every mode, ``settings.curtailment`` < 1):
       :math:`P = \min(P_a, c P_r)`;
    2. volt-watt (``volt_watt``, ``volt_var_volt_watt``): the cap's lagged fraction
       :math:`w_k` (:func:`response_lag` of :func:`volt_watt_p_frac`),
       :math:`P = \min(P, w_k P_r)`;
    3. reactive power: volt-var (``volt_var``, ``volt_var_volt_watt``)
       :math:`Q = x_k S` with :math:`x_k` the lagged :func:`volt_var_q_frac`; constant power
       factor :math:`Q = \mp P \tan\varphi` (:func:`constant_pf_q_kvar`);
    4. the kVA limit (every mode but ``unity``): :func:`apparent_power_limit`.

    ``"unity"`` is the paper's PV (section 2.2.1: PV at unity power factor): :math:`Q = 0` and
    no limit at the kVA rating (the output may exceed the nameplate under cloud enhancement,
    as in :func:`pvcosim.weather.pv.pv_power_kw`), so the default runs are those of a
    pvcosim without inverter functions, value for value. The lag acts on the curves'
    outputs, before the limits: a limit that binds does not wind the response up.

    Examples
    --------
    Category B volt-var, a 10 kW PV at 1.05 p.u., no lag left (the first step):

    >>> from pvcosim.weather.inverter import InverterSettings, inverter_step
    >>> s = InverterSettings(mode="volt_var")
    >>> p, q, st = inverter_step([9.0], [1.05], [10.0], s, 60.0)
    >>> [round(float(p[0]), 6), round(float(q[0]), 6)]
    [9.0, -2.2]
    >>> unity = InverterSettings()
    >>> [x.tolist() for x in inverter_step([10.3], [1.2], [10.0], unity, 60.0)[:2]]
    [[10.3], [0.0]]
    """
    p = np.asarray(p_avail_kw, dtype=np.float64)
    rated = np.asarray(rated_kw, dtype=np.float64)
    v = np.asarray(v_pu, dtype=np.float64)
    mode = settings.mode
    if mode not in INVERTER_MODES:
        raise ValueError(f"mode must be one of {INVERTER_MODES}, got {mode!r}")
    if np.any(np.asarray(settings.curtailment) < 1.0):
        p = curtail_p_kw(p, rated, settings.curtailment)
    if mode == "unity":
        return p, np.zeros(np.shape(p)), None
    s_rated = settings.kva_ratio * rated
    q_frac = p_frac = None
    if mode in ("volt_watt", "volt_var_volt_watt"):
        target = volt_watt_p_frac(v, settings.volt_watt_v_pu, settings.volt_watt_p)
        prev = target if state is None or state.p_frac is None else state.p_frac
        p_frac = response_lag(prev, target, dt_s, settings.volt_watt_response_s)
        p = np.minimum(p, p_frac * rated)
    if mode in ("volt_var", "volt_var_volt_watt"):
        target = volt_var_q_frac(v, settings.volt_var_v_pu, settings.volt_var_q)
        prev = target if state is None or state.q_frac is None else state.q_frac
        q_frac = response_lag(prev, target, dt_s, settings.volt_var_response_s)
        q = q_frac * s_rated
    elif mode == "constant_pf":
        q = constant_pf_q_kvar(p, settings.power_factor, settings.absorbing)
    else:  # volt_watt alone: unity power factor
        q = np.zeros(np.shape(p))
    p, q = apparent_power_limit(p, q, s_rated, settings.priority)
    new_state = None if mode == "constant_pf" else InverterState(q_frac=q_frac, p_frac=p_frac)
    return p, q, new_state
