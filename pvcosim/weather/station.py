"""The site of the paper's weather: NREL MIDC station UAT (University of Arizona OASIS), Tucson AZ.

Its coordinates and time zone, the Linke turbidity of its July clear sky, and the NOAA climate
normals of Tucson that the synthetic day, the mains water and the typical-year days start from.
Constants only: every other weather module may import this one, it imports none.
"""

from __future__ import annotations

__all__ = [
    "TUCSON_LATITUDE",
    "TUCSON_LONGITUDE",
    "TUCSON_ALTITUDE_M",
    "TUCSON_TZ",
    "LINKE_TURBIDITY_JULY",
    "T_MAX_JULY_C",
    "T_MIN_JULY_C",
    "T_MAX_HOUR",
    "T_DEW_JULY_C",
    "T_ANNUAL_MEAN_C",
    "T_MONTHLY_RANGE_C",
]

# --- site: NREL MIDC station UAT (University of Arizona OASIS), Tucson AZ -----------------------
TUCSON_LATITUDE = 32.2297  #: [deg N]
TUCSON_LONGITUDE = -110.9553  #: [deg E] (110.9553 W)
TUCSON_ALTITUDE_M = 786.0  #: [m]
TUCSON_TZ = "Etc/GMT+7"  #: MST, UTC-7 all year (Arizona keeps no daylight saving time)

#: Linke turbidity used for the clear sky [-]: pvlib's monthly climatology (Remund et al. 2003,
#: SoDa) gives 3.30 at the UAT site for July; fixed here so nothing depends on the lookup file.
LINKE_TURBIDITY_JULY = 3.3

# --- climate of Tucson (NOAA NCEI U.S. Climate Normals 1991-2020, Tucson Intl AP, USW00023160) --
#: July mean daily maximum air temperature [C] (100.6 F).
T_MAX_JULY_C = 38.1
#: July mean daily minimum air temperature [C] (75.0 F).
T_MIN_JULY_C = 23.9
#: Hour (local standard time) of the daily maximum [h]; the climatological maximum in the
#: desert Southwest falls mid-afternoon, 15:00-16:00 LST.
T_MAX_HOUR = 15.5
#: July mean dew point [C] (about 54 F; monsoon-season moisture). With it the dawn RH is ~47 %
#: and the mid-afternoon RH ~21 %, close to the station's July climatology (roughly 40-50 % at
#: dawn, 20-25 % in the afternoon).
T_DEW_JULY_C = 12.0
#: Annual mean air temperature [C] (about 70.9 F).
T_ANNUAL_MEAN_C = 21.6
#: Difference between the warmest (July) and coldest (December/January) monthly means [C]
#: (about 35 F).
T_MONTHLY_RANGE_C = 19.4
