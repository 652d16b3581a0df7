"""Long runs: the progress line (simulated date, time left) and the start date of a weather
table without building it."""

from __future__ import annotations

import datetime as dt

from pvcosim.launch.supervision import Progress, _duration
from pvcosim.weather.sources import start_date


def test_the_progress_line_shows_the_simulated_date_and_the_time_left():
    bar = Progress(3 * 1440, start=dt.datetime(2019, 1, 13), tty=False)
    line = bar.line(1440 + 800, 30.0)
    assert line.startswith("2019-01-14 13:20  minute 2240/4320")
    # 30 s for 2240 minutes: 75 minutes a second, and 2080 left take 27.9 s
    assert line.endswith("30.0 s (75 min/s), 27.9 s left")
    assert Progress(10).line(10, 1.0) == "minute 10/10  1.0 s (10 min/s)"  # done: no estimate
    assert Progress(10).line(0, 0.0) == "minute 0/10  0.0 s"  # before the first: no rate
    # 10-s steps: the clock with seconds, the count in steps
    ten = Progress(360, start=dt.datetime(2019, 1, 13, 12), tty=False, step_s=10)
    assert ten.line(7, 1.0).startswith("2019-01-13 12:01:10  step 7/360")
    assert _duration(59.94) == "59.9 s" and _duration(725) == "12 min 05 s"
    assert _duration(7380) == "2 h 03 min"


def test_start_date_of_each_weather_source():
    assert start_date({"source": "synthetic", "date": "2019-04-08"}) == "2019-04-08"
    assert start_date({"source": "epw", "date": "01-14"}) == "2019-01-14"
    assert start_date({"source": "psm3", "date": "2021-01-14", "path": "x"}) == "2019-01-14"
    assert start_date({"source": "epw"}) == "2019-07-15"
    assert start_date({"source": "midc", "path": "x"}) is None
