"""Solar PV output of the paper, eqs (3)-(5): temperature-corrected efficiency x irradiance.

All functions are pure and vectorised: scalars and numpy arrays broadcast by the usual numpy
rules, so one call evaluates a ``(n_bus, M)`` block, e.g.
``pv_power_kw(w.ghi_w_m2[None, :], w.t_out_c[None, :], nameplate_kw[:, None])``.

Names and units follow ``docs/glossary.md``; PV output is generation, ``p_pv_kw >= 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Irradiance at standard test conditions (STC) [W/m2].
G_STC_W_M2 = 1000.0

__all__ = [
    "G_STC_W_M2",
    "cell_temperature_noct",
    "cell_temperature_printed",
    "CELL_TEMPERATURE_FORMS",
    "pv_aperture_m2",
    "pv_efficiency",
    "pv_power_kw",
]


def cell_temperature_noct(
    t_air_c: ArrayLike,
    ghi_w_m2: ArrayLike,
    t_noct_c: float = 45.0,
    g_noct_w_m2: float = 800.0,
    t_air_noct_c: float = 20.0,
) -> np.ndarray:
    r"""Cell temperature from ambient temperature and irradiance by the NOCT method, eq (5).

    Parameters
    ----------
    t_air_c : array_like
        Ambient (outdoor dry-bulb) air temperature :math:`T_a` [C].
    ghi_w_m2 : array_like
        Irradiance on the array :math:`G_T` [W/m2]; the paper uses global horizontal
        irradiance. Negative values (night-time pyranometer offsets) are clipped to 0.
    t_noct_c : float, default 45.0
        Nominal operating cell temperature :math:`T_{NOCT}` [C]. 45 C is the typical value for
        open-rack crystalline-silicon modules [3]_, [4]_.
    g_noct_w_m2 : float, default 800.0
        Irradiance of the nominal terrestrial environment :math:`G_{NOCT}` [W/m2].
    t_air_noct_c : float, default 20.0
        Ambient temperature of the nominal terrestrial environment :math:`T_{a,NOCT}` [C].

    Returns
    -------
    numpy.ndarray
        Cell temperature :math:`T_c` [C], the broadcast shape of the inputs.

    Notes
    -----
    The NOCT is the cell temperature of an open-circuited module at
    :math:`G_{NOCT} = 800` W/m2, :math:`T_{a,NOCT} = 20` C and 1 m/s wind [2]_, [4]_. Assuming
    the heat-loss coefficient and the absorbed fraction do not change, the temperature rise
    above ambient is proportional to irradiance, which gives [3]_:

    .. math::

        T_c = T_a + \frac{G_T}{G_{NOCT}} \left(T_{NOCT} - T_{a,NOCT}\right)

    The paper [1]_ prints eq (5) as :math:`T_c = T_a + G_T/G_{NOCT}\,(T_{NOCT} - T_a)`, with the
    *current* ambient temperature inside the bracket. That form would give
    :math:`T_c = T_{NOCT}` at :math:`G_T = G_{NOCT}` whatever the ambient temperature (a module
    at 800 W/m2 would be at 45 C on a 5 C winter day and on a 40 C summer day alike), and a
    cell *colder* than ambient whenever :math:`T_a > T_{NOCT}`. It contradicts the NOCT
    definition (the rise above ambient at the reference condition is
    :math:`T_{NOCT} - T_{a,NOCT}`), so the standard form is implemented; it coincides with the
    printed one only when :math:`T_a = 20` C.

    The electrical-efficiency correction to the rise, :math:`(1 - \eta_c/\tau\alpha)`, which
    Duffie & Beckman [3]_ include, is neglected here as in the paper; it lowers the rise by
    about 15 % for a 13 %-efficient module.

    The same correlation is ``pvlib.temperature.ross(ghi_w_m2, t_air_c, noct=t_noct_c)``
    (``tests/test_pv.py`` checks the two agree over random states). It is written out here
    because importing pvlib costs 2-3 s of CPU in each process that computes PV, which the
    services avoid (the weather cache, ``docs/weather_pv.md``).

    References
    ----------
    .. [1] The paper pvcosim rebuilds (docs/paper.md), section 2.3, eq (5), and its refs [31], [32]
       (NOCT cell temperature correlation; nominal terrestrial environment).
    .. [2] R. G. Ross, "Interface design considerations for terrestrial solar cell modules,"
       Proc. 12th IEEE Photovoltaic Specialists Conf., pp. 801-806, 1976.
    .. [3] J. A. Duffie and W. A. Beckman, *Solar Engineering of Thermal Processes*, 4th ed.,
       Wiley, 2013, ch. 23 (photovoltaics: cell temperature from the NOCT; NOCT values of
       typical flat-plate c-Si modules are in the mid-40s C).
    .. [4] E. Skoplaki and J. A. Palyvos, "Operating temperature of photovoltaic modules: A
       survey of pertinent correlations," Renewable Energy 34(1), pp. 23-29, 2009 (the NOCT
       correlation and its variants; 45 C is the usual nominal NOCT of c-Si modules).

    Examples
    --------
    The rise above ambient is 25 C at 800 W/m2, whatever the air temperature:

    >>> from pvcosim.weather.pv import cell_temperature_noct
    >>> cell_temperature_noct([20.0, 35.0], [0.0, 800.0]).tolist()
    [20.0, 60.0]
    >>> float(cell_temperature_noct(30.0, 1000.0))
    61.25
    """
    g = np.clip(np.asarray(ghi_w_m2, dtype=np.float64), 0.0, None)
    t_a = np.asarray(t_air_c, dtype=np.float64)
    return t_a + g / g_noct_w_m2 * (t_noct_c - t_air_noct_c)


def cell_temperature_printed(
    t_air_c: ArrayLike,
    ghi_w_m2: ArrayLike,
    t_noct_c: float = 45.0,
    g_noct_w_m2: float = 800.0,
) -> np.ndarray:
    r"""Cell temperature by eq (5) exactly as the paper prints it (a sensitivity option).

    Parameters
    ----------
    t_air_c, ghi_w_m2, t_noct_c, g_noct_w_m2
        As in :func:`cell_temperature_noct`.

    Returns
    -------
    numpy.ndarray
        Cell temperature [C].

    Notes
    -----
    .. math:: T_c = T_a + \frac{G_T}{G_{NOCT}} \left(T_{NOCT} - T_a\right)

    Not the NOCT method (see :func:`cell_temperature_noct` for why); kept so that a study can
    show how much the paper's printed form changes the results (``pv.cell_temperature =
    "printed"``).

    Examples
    --------
    At 800 W/m2 the printed form gives the NOCT whatever the air temperature:

    >>> from pvcosim.weather.pv import cell_temperature_printed
    >>> cell_temperature_printed([20.0, 35.0], [800.0, 800.0]).tolist()
    [45.0, 45.0]
    """
    g = np.clip(np.asarray(ghi_w_m2, dtype=np.float64), 0.0, None)
    t_a = np.asarray(t_air_c, dtype=np.float64)
    return t_a + g / g_noct_w_m2 * (t_noct_c - t_a)


#: Forms of eq (5): ``"noct"`` (the NOCT method, default) and ``"printed"`` (as printed).
CELL_TEMPERATURE_FORMS = ("noct", "printed")


def pv_efficiency(
    t_cell_c: ArrayLike,
    eta_tref: float = 0.125,
    beta_ref_per_c: float = 0.0044,
    t_ref_c: float = 25.0,
) -> np.ndarray:
    r"""Temperature-corrected PV conversion efficiency, eq (4).

    Parameters
    ----------
    t_cell_c : array_like
        Cell temperature :math:`T_c` [C].
    eta_tref : float, default 0.125
        Efficiency at the reference cell temperature and 1000 W/m2, :math:`\eta_{T_{ref}}` [-].
        The paper's 0.125 folds an inverter efficiency of about 0.95 into the module value of
        0.13 (0.13 x 0.95 = 0.1235, rounded), so the result is AC output per irradiance.
    beta_ref_per_c : float, default 0.0044
        Temperature coefficient of efficiency :math:`\beta_{ref}` [1/C], the value for
        crystalline silicon [1]_, [3]_.
    t_ref_c : float, default 25.0
        Reference cell temperature :math:`T_{ref}` [C] (standard test conditions).

    Returns
    -------
    numpy.ndarray
        Efficiency :math:`\eta_c` [-], clipped at 0 (reached only at :math:`T_c > 250` C).

    Notes
    -----
    .. math::

        \eta_c = \eta_{T_{ref}} \left[1 - \beta_{ref} \left(T_c - T_{ref}\right)\right]

    The irradiance dependence of efficiency is neglected, as in the paper and in Evans [2]_.

    References
    ----------
    .. [1] The paper pvcosim rebuilds (docs/paper.md), section 2.3, eq (4), and its refs [29], [30].
    .. [2] D. L. Evans, "Simplified method for predicting photovoltaic array output," Solar
       Energy 27(6), pp. 555-560, 1981.
    .. [3] E. Skoplaki and J. A. Palyvos, "On the temperature dependence of photovoltaic
       module electrical performance: A review of efficiency/power correlations," Solar
       Energy 83(5), pp. 614-624, 2009.

    Examples
    --------
    >>> from pvcosim.weather.pv import pv_efficiency
    >>> pv_efficiency([25.0, 60.0]).round(5).tolist()
    [0.125, 0.10575]
    """
    t_c = np.asarray(t_cell_c, dtype=np.float64)
    return np.clip(eta_tref * (1.0 - beta_ref_per_c * (t_c - t_ref_c)), 0.0, None)


def pv_aperture_m2(nameplate_kw: ArrayLike, eta_tref: float = 0.125) -> np.ndarray:
    r"""Aperture area that makes the nameplate the output at standard test conditions.

    Parameters
    ----------
    nameplate_kw : array_like
        PV nameplate (AC) rating [kW].
    eta_tref : float, default 0.125
        Efficiency at standard test conditions [-].

    Returns
    -------
    numpy.ndarray
        Aperture area :math:`A = P_{nameplate} / (\eta_{T_{ref}} G_{STC})` [m2].

    Examples
    --------
    >>> from pvcosim.weather.pv import pv_aperture_m2
    >>> pv_aperture_m2([5.0, 10.0]).tolist()
    [40.0, 80.0]
    """
    return np.asarray(nameplate_kw, dtype=np.float64) * 1000.0 / (eta_tref * G_STC_W_M2)


def pv_power_kw(
    ghi_w_m2: ArrayLike,
    t_air_c: ArrayLike,
    nameplate_kw: ArrayLike,
    eta_tref: float = 0.125,
    beta_ref_per_c: float = 0.0044,
    t_ref_c: float = 25.0,
    t_noct_c: float = 45.0,
    g_noct_w_m2: float = 800.0,
    t_air_noct_c: float = 20.0,
    cell_temperature: str = "noct",
) -> np.ndarray:
    r"""PV AC output at the maximum power point, eq (3) with eqs (4)-(5).

    Parameters
    ----------
    ghi_w_m2 : array_like
        Global horizontal irradiance :math:`G_T` [W/m2] (the paper applies GHI to the
        arrays, i.e. horizontal modules). Negative values are clipped to 0.
    t_air_c : array_like
        Outdoor air temperature :math:`T_a` [C].
    nameplate_kw : array_like
        PV nameplate rating [kW], the output at standard test conditions.
    eta_tref, beta_ref_per_c, t_ref_c : float
        Efficiency model parameters, see :func:`pv_efficiency`.
    t_noct_c, g_noct_w_m2, t_air_noct_c : float
        Cell temperature model parameters, see :func:`cell_temperature_noct`.
    cell_temperature : {"noct", "printed"}
        Form of eq (5): :func:`cell_temperature_noct` (default) or
        :func:`cell_temperature_printed`.

    Returns
    -------
    numpy.ndarray
        ``p_pv_kw`` [kW], generation positive, the broadcast shape of the inputs (e.g.
        ``nameplate_kw[:, None]`` with ``ghi_w_m2[None, :]`` gives buses x minutes).

    Notes
    -----
    .. math::

        P_m = \eta_c A G_T, \qquad A = \frac{P_{nameplate}}{\eta_{T_{ref}} \cdot
        1000\ \mathrm{W/m^2}}

    so that :math:`P_m = P_{nameplate}` at :math:`G_T = 1000` W/m2 and :math:`T_c = 25` C, and
    in general :math:`P_m = P_{nameplate}\,(\eta_c/\eta_{T_{ref}})\,(G_T/1000)`. No clipping at
    the nameplate is applied: cloud-enhancement irradiance above 1000 W/m2 on a cool cell can
    exceed it slightly, as the paper's model would.

    References
    ----------
    .. [1] The paper pvcosim rebuilds (docs/paper.md), section 2.3, eqs (3)-(5), and its refs
       [29]-[32].

    Examples
    --------
    The nameplate at standard test conditions (1000 W/m2 on a 25 C cell, which the NOCT
    correlation gives at -6.25 C of air), less on a hot cell:

    >>> import numpy as np
    >>> from pvcosim.weather.pv import pv_power_kw
    >>> float(pv_power_kw(1000.0, -6.25, 5.0))
    5.0
    >>> pv_power_kw([0.0, 500.0, 1000.0], 30.0, 5.0).round(3).tolist()
    [0.0, 2.273, 4.203]

    Buses x minutes in one call:

    >>> ghi_w_m2, nameplate_kw = np.array([0.0, 500.0, 1000.0]), np.array([5.0, 10.0])
    >>> pv_power_kw(ghi_w_m2[None, :], 30.0, nameplate_kw[:, None]).round(3).tolist()
    [[0.0, 2.273, 4.203], [0.0, 4.546, 8.405]]
    """
    g = np.clip(np.asarray(ghi_w_m2, dtype=np.float64), 0.0, None)
    if cell_temperature == "noct":
        t_c = cell_temperature_noct(t_air_c, g, t_noct_c, g_noct_w_m2, t_air_noct_c)
    elif cell_temperature == "printed":
        t_c = cell_temperature_printed(t_air_c, g, t_noct_c, g_noct_w_m2)
    else:
        raise ValueError(f"cell_temperature must be one of {CELL_TEMPERATURE_FORMS}")
    eta = pv_efficiency(t_c, eta_tref, beta_ref_per_c, t_ref_c)
    area_m2 = pv_aperture_m2(nameplate_kw, eta_tref)
    return eta * area_m2 * g / 1000.0
