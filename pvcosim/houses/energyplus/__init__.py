"""The paper's engine: the DOE/PNNL prototype dwelling in EnergyPlus 25.2, one state per house.

:mod:`~pvcosim.houses.energyplus.idf` brings the EnergyPlus test house to 25.2,
:mod:`~pvcosim.houses.energyplus.dwelling` writes each house's epJSON from its draws,
:mod:`~pvcosim.houses.energyplus.epw` the run's weather as the houses' weather file,
:mod:`~pvcosim.houses.energyplus.runtime` loads EnergyPlus's API, and
:mod:`~pvcosim.houses.energyplus.engine` steps the states minute by minute in lockstep with the
pool (``houses.model = "energyplus"``).
"""
