"""Voltage control: everything the controller service runs.

- :mod:`~pvcosim.control.strategy_api`: the strategy interface (set-up, observation, commands) a
  researcher implements (docs/controllers.md; :mod:`~pvcosim.control.api` re-exports it under
  its former name);
- :mod:`~pvcosim.control.strategies`: the strategies shipped, the paper's among them;
- :mod:`~pvcosim.control.enforce`: what the service enforces on any strategy's commands
  (lock-outs, the thermostat band, the shape of the commands);
- :mod:`~pvcosim.control.flexibility`: the paper's four unit groups and available flexibility;
- :mod:`~pvcosim.control.voltage_control`: the paper's priority procurement and setpoint reset.
"""
