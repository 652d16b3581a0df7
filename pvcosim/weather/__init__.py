"""Weather and PV: what the orchestrator publishes each minute and what the PV service makes of it.

From the bottom up (each module imports only those above it):

- :mod:`~pvcosim.weather.station`: the UAT station in Tucson and its climate normals;
- :mod:`~pvcosim.weather.climate`: Tucson's climate by month;
- :mod:`~pvcosim.weather.sun`: solar position and clear sky (pvlib);
- :mod:`~pvcosim.weather.temperatures`: diurnal air temperature, humidity, mains water and
  ground temperature;
- :mod:`~pvcosim.weather.series`: :class:`~pvcosim.weather.series.Weather`, the minute series
  every source returns, and the cloud model's parameters;
- :mod:`~pvcosim.weather.steps`: the weather at simulation steps of any length;
- the sources by kind: :mod:`~pvcosim.weather.synthetic` (seeded synthetic Tucson day),
  :mod:`~pvcosim.weather.midc` (measured MIDC file), the typical year (EPW, TMY3, PSM3):
  :mod:`~pvcosim.weather.tmy` (the files), :mod:`~pvcosim.weather.tmy_interpolation` (hours to
  minutes), :mod:`~pvcosim.weather.tmy_clouds` (sub-hourly clouds) and
  :mod:`~pvcosim.weather.tmy_day` (a day's minutes);
- :mod:`~pvcosim.weather.cache`: a run's weather built once and kept;
- :mod:`~pvcosim.weather.sources`: the run's weather from the scenario's ``[weather]`` table;
- :mod:`~pvcosim.weather.pv`: PV power of every bus (paper eqs 3-5).
"""
