"""The houses: everything the building-pool service simulates.

- :mod:`~pvcosim.houses.params`: every house's parameters, drawn from the scenario seed and the
  house id;
- :mod:`~pvcosim.houses.fmu_set`: the house FMUs (``fmus/house``) loaded through fmpy and stepped
  by one C loop over the FMI calls;
- :mod:`~pvcosim.houses.thermostat`: deadband thermostats and anti-cycling lock-outs (the rule
  that no command can break);
- :mod:`~pvcosim.houses.occupancy`: occupancy and hot-water draw schedules;
- :mod:`~pvcosim.houses.cycling`: cycling rate against run-time fraction (paper eq 1);
- :mod:`~pvcosim.houses.pool`: one pool of houses stepped ``run.step_s`` seconds at a time (60 by
  default; what the service wraps).
"""
