"""The weather of a run, from the scenario's ``[weather]`` table: which source builds it.

The paper (section 2.1.3) drives both the buildings and the PV model with 1-minute measurements
from the NREL MIDC / University of Arizona OASIS station in Tucson, AZ, for 2019. Three kinds of
source are provided, each in a module of its own:

* ``source = "synthetic"``: a seeded synthetic Tucson day (:mod:`pvcosim.weather.synthetic`);
* ``source = "midc"``: a measured MIDC raw 1-minute file, such as the UAT station's, with the
  gaps filled (:mod:`pvcosim.weather.midc`);
* ``source = "epw"``, ``"tmy3"`` or ``"psm3"``: a day (or days) of a measured typical
  meteorological year (the Tucson airport EPW is shipped), read by :mod:`pvcosim.weather.tmy`
  and turned into minutes with the seeded clouds by :mod:`pvcosim.weather.tmy_day`.

:func:`load_weather` builds any of them from the scenario's ``[weather]`` table, after
:func:`validate_weather_spec` has checked it, and keeps what it built
(:mod:`pvcosim.weather.cache`). Every source returns a :class:`pvcosim.weather.series.Weather`:
minute ``k`` (``0 .. M-1``) starts at local standard-time midnight (MST, UTC-7, no daylight
saving in Arizona); values are the mean over ``[k, k+1)`` minutes. See ``docs/weather_pv.md``
for the models and their sources.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
from dataclasses import fields
from pathlib import Path
from typing import Any

from pvcosim import userfiles
from pvcosim.weather import cache, tmy, tmy_day
from pvcosim.weather.midc import read_midc
from pvcosim.weather.series import CloudParams, Weather
from pvcosim.weather.synthetic import synthetic_tucson_day
from pvcosim.weather.tmy_clouds import CLOUD_KEYS_NOT_APPLICABLE

__all__ = ["TMY_DEFAULT_DATE", "load_weather", "start_date", "validate_weather_spec"]

_CLOUD_FIELDS = {f.name: f for f in fields(CloudParams)}
_PROBABILITIES = ("enhancement_prob",)
_FRACTIONS = ("kc_cloudy_mean", "kc_min", "beam_transmittance")

_SOURCES = ("synthetic", "midc", "epw", "tmy3", "psm3")
#: Sources read from a typical-meteorological-year file (pvcosim.weather.tmy).
_TMY_SOURCES = ("epw", "tmy3", "psm3")
_KEYS = {
    "synthetic": {"source", "date", "cloud", "base_dir"},
    "midc": {"source", "path", "base_dir"},
    "epw": {"source", "path", "date", "cloud", "base_dir"},
    "tmy3": {"source", "path", "date", "cloud", "base_dir"},
    "psm3": {"source", "path", "date", "cloud", "base_dir"},
}
#: Day of the typical year used when a typical-year source gives no ``weather.date``.
TMY_DEFAULT_DATE = "07-15"


def _resolve(spec: dict[str, Any]) -> Path:
    p = Path(str(spec["path"])).expanduser()
    if not p.is_absolute() and spec.get("base_dir") is not None:
        p = Path(str(spec["base_dir"])) / p
    return p


def _tmy_path(spec: dict[str, Any]) -> Path:
    """The typical-year file of a spec: ``path`` resolved, or the shipped Tucson EPW."""
    if "path" not in spec:
        return tmy.default_path()
    return _resolve(spec)


def validate_weather_spec(spec: dict, minutes: int | None = None) -> list[str]:
    """Every problem of a scenario ``[weather]`` table, each message naming its key.

    Parameters
    ----------
    spec : dict
        ``{"source": "synthetic", "date": "2019-07-15", "cloud": {...}}``,
        ``{"source": "midc", "path": "data/x.txt"}`` or
        ``{"source": "epw", "date": "07-15", "path": "x.epw", "cloud": {...}}`` (``"tmy3"``
        likewise); the caller may add ``base_dir`` against which a relative ``path`` is
        resolved.
    minutes : int, optional
        Minutes the run needs from minute 0 (``run.start_minute + run.minutes``). Given, a
        typical-year day is checked to leave that many minutes before 31 December 24:00.

    Returns
    -------
    list of str
        Empty when the table is valid, e.g. ``["weather.path: file not found: /x/y.txt"]``.
        A typical-year file is read (and cached) to check it.
    """
    if not isinstance(spec, dict):
        return [f"weather: must be a table, got {type(spec).__name__}"]
    problems: list[str] = []
    source = spec.get("source")
    if source is None:
        problems.append(f"weather.source: missing (one of {list(_SOURCES)})")
        allowed = set().union(*_KEYS.values())
    elif not isinstance(source, str) or source not in _SOURCES:
        problems.append(f"weather.source: unknown source {source!r} (one of {list(_SOURCES)})")
        allowed = set().union(*_KEYS.values())
    else:
        allowed = _KEYS[source]
    for key in sorted(set(spec) - allowed, key=str):
        why = f" for source {source!r}" if source in _SOURCES else ""
        problems.append(f"weather.{key}: unknown key{why}")

    tmy_source = source in _TMY_SOURCES
    month_day = None
    if "date" in spec and tmy_source:
        try:
            month_day = tmy.parse_tmy_date(spec["date"])
        except ValueError as exc:
            problems.append(f"weather.date: {exc}")
    elif "date" in spec:
        d = spec["date"]
        if isinstance(d, _dt.datetime) or not isinstance(d, (str, _dt.date)):
            problems.append(f"weather.date: must be an ISO date YYYY-MM-DD, got {d!r}")
        elif isinstance(d, str):
            try:
                _dt.date.fromisoformat(d)
            except ValueError:
                problems.append(f"weather.date: bad date {d!r} (expected YYYY-MM-DD)")
    elif tmy_source:
        month_day = tmy.parse_tmy_date(TMY_DEFAULT_DATE)

    if "cloud" in spec:
        problems.extend(_validate_cloud(spec["cloud"], source))

    if source == "midc":
        if "path" not in spec:
            problems.append("weather.path: missing (the MIDC file to read)")
        elif not isinstance(spec["path"], (str, Path)) or str(spec["path"]) == "":
            problems.append(f"weather.path: must be a file path string, got {spec['path']!r}")
        else:
            problems.extend(_file_problems(_resolve(spec)))
    elif tmy_source:
        file_problems, year = _validate_tmy_file(spec, source)
        problems.extend(file_problems)
        if month_day is not None and year is not None:
            problems.extend(_validate_tmy_span(year, month_day, minutes))
    if "base_dir" in spec and not isinstance(spec["base_dir"], (str, Path)):
        problems.append(f"weather.base_dir: must be a directory path, got {spec['base_dir']!r}")

    return problems


def _file_problems(p: Path) -> list[str]:
    """``weather.path`` must be a regular file of at most a year of minutes
    (:data:`pvcosim.userfiles.WEATHER_LIMIT_BYTES`), checked before it is read."""
    try:
        userfiles.check_regular(p, userfiles.WEATHER_LIMIT_BYTES, "a weather file")
    except FileNotFoundError:
        return [f"weather.path: file not found: {p}"]
    except userfiles.UserFileError as exc:
        return [f"weather.path: {exc}"]
    except OSError as exc:
        return [f"weather.path: {p}: cannot read: {exc.strerror or exc}"]
    return []


def _validate_tmy_span(year: Any, month_day: tuple[int, int], minutes: int | None) -> list[str]:
    """The run's minutes from ``weather.date`` must lie in the file's days (all 365, or the
    days of an excerpt)."""
    day = f"{month_day[0]:02d}-{month_day[1]:02d}"
    left = tmy.span_minutes_left(year, *month_day)
    if left <= 0:
        return [f"weather.date: {day} is not in {year.path} (it holds {year.days_label()})"]
    if isinstance(minutes, int) and not isinstance(minutes, bool) and minutes > left:
        if year.full_year:
            end = "31 December 24:00 of the typical year"
        else:
            end = f"{year.days_label()[-5:]} 24:00, the end of the excerpt {year.path}"
        return [
            f"weather.date: {day} leaves {left} minutes (to {end}), the run needs {minutes} "
            "(run.start_minute + run.minutes); choose an earlier weather.date or fewer "
            "run.minutes"
        ]
    return []


def _validate_tmy_file(spec: dict[str, Any], source: str) -> tuple[list[str], Any]:
    """Problems of a typical-year source's file, and the file read (None if it cannot be)."""
    if "path" not in spec:
        if source in ("tmy3", "psm3"):
            return [
                f"weather.path: missing (the {source.upper()} file to read; none is shipped: "
                'the shipped Tucson typical year is the EPW file, source = "epw")'
            ], None
    elif not isinstance(spec["path"], (str, Path)) or str(spec["path"]) == "":
        return [f"weather.path: must be a file path string, got {spec['path']!r}"], None
    if "base_dir" in spec and not isinstance(spec["base_dir"], (str, Path)):
        return [], None  # reported on its own key
    p = _tmy_path(spec)
    bad = _file_problems(p)
    if bad:
        return bad, None
    try:
        return [], tmy.read_typical_year(p, source)
    except tmy.TypicalYearError as exc:
        return [f"weather.path: {exc}"], None


def _validate_cloud(cloud: Any, source: Any = "synthetic") -> list[str]:
    if not isinstance(cloud, dict):
        return [f"weather.cloud: must be a table, got {type(cloud).__name__}"]
    problems = []
    tmy_source = source in _TMY_SOURCES
    not_applicable: tuple[str, ...] = CLOUD_KEYS_NOT_APPLICABLE if tmy_source else ()
    for key, val in cloud.items():
        where = f"weather.cloud.{key}"
        f = _CLOUD_FIELDS.get(key)
        if f is None:
            problems.append(f"{where}: unknown cloud parameter (known: {sorted(_CLOUD_FIELDS)})")
            continue
        if key in not_applicable:
            problems.append(
                f"{where}: does not apply to source {source!r} (the file's hours say when and "
                "how cloudy it is, and its temperature already carries the clouds)"
            )
            continue
        if key == "enabled":
            if not isinstance(val, bool):
                problems.append(f"{where}: must be true or false, got {val!r}")
            continue
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            problems.append(f"{where}: must be a number, got {val!r}")
            continue
        if val < 0:
            problems.append(f"{where}: must be >= 0, got {val}")
        elif key in _PROBABILITIES and val > 1:
            problems.append(f"{where}: is a probability, must be <= 1, got {val}")
        elif key in _FRACTIONS and val > 1:
            problems.append(f"{where}: must be <= 1, got {val}")
        elif key == "kc_max" and val < 1:
            problems.append(f"{where}: must be >= 1, got {val}")
        elif key in ("mean_clear_min", "mean_cloudy_min") and val < 1:
            problems.append(f"{where}: mean dwell time must be >= 1 minute, got {val}")
    if not problems and not tmy_source:
        merged = dataclasses.replace(CloudParams(), **cloud)
        m, s = merged.kc_cloudy_mean, merged.kc_cloudy_sd
        if not (0 < m < 1) or s <= 0 or s * s >= m * (1 - m):
            problems.append(
                f"weather.cloud.kc_cloudy_sd: needs 0 < kc_cloudy_mean < 1 and "
                f"0 < kc_cloudy_sd < sqrt(mean*(1-mean)), got mean={m}, sd={s}"
            )
    return problems


def start_date(spec: dict) -> str | None:
    """ISO date of minute 0 of a valid ``[weather]`` table, without building the weather
    (None for a measured MIDC file: its first stamp tells)."""
    source = spec.get("source")
    if source == "synthetic":
        d = spec.get("date", "2019-07-15")
        return d.isoformat() if isinstance(d, _dt.date) else str(d)
    if source in _TMY_SOURCES:
        month, day = tmy.parse_tmy_date(spec.get("date", TMY_DEFAULT_DATE))
        return f"{tmy.TMY_YEAR}-{month:02d}-{day:02d}"
    return None


def load_weather(spec: dict, seed: int, minutes: int) -> Weather:
    """Build the run's weather from the scenario's ``[weather]`` table.

    Parameters
    ----------
    spec : dict
        The ``[weather]`` table (see :func:`validate_weather_spec`), plus ``base_dir``.
    seed : int
        Scenario seed (synthetic clouds; sub-hourly clouds of a typical-year day).
    minutes : int
        Number of minutes ``M`` of the run; a measured file must hold at least that many and
        is cut to ``M``; a typical-year day must leave that many before 31 December 24:00.

    Raises
    ------
    ValueError
        Listing every problem of the table, or if a file is too short.

    Notes
    -----
    Built once and kept: a later call with the same table, seed, minutes, file contents and
    code reads what the first one built (:mod:`pvcosim.weather.cache`).
    """
    problems = validate_weather_spec(spec, minutes)
    if problems:
        raise ValueError("invalid [weather] table:\n  " + "\n  ".join(problems))
    source = spec["source"]
    files = [] if source == "synthetic" else \
        [_tmy_path(spec) if source in _TMY_SOURCES else _resolve(spec)]  # fmt: skip
    return cache.cached(lambda: _build_weather(spec, seed, minutes), spec, seed, minutes, files)


def _build_weather(spec: dict, seed: int, minutes: int) -> Weather:
    """:func:`load_weather` of a checked ``spec``, built (no cache)."""
    if spec["source"] == "synthetic":
        date = spec.get("date", "2019-07-15")
        if isinstance(date, _dt.date):
            date = date.isoformat()
        cloud = dataclasses.replace(CloudParams(), **spec.get("cloud", {}))
        return synthetic_tucson_day(seed, date=date, minutes=minutes, cloud=cloud)
    if spec["source"] in _TMY_SOURCES:
        year = tmy.read_typical_year(_tmy_path(spec), spec["source"])
        cloud = dataclasses.replace(CloudParams(), **spec.get("cloud", {}))
        date = spec.get("date", TMY_DEFAULT_DATE)
        return tmy_day.typical_year_weather(year, date, minutes, seed, cloud)
    w = read_midc(_resolve(spec))
    if len(w) < minutes:
        raise ValueError(
            f"weather.path: {w.source[5:]} holds {len(w)} minutes, the run needs {minutes}"
        )
    return w.head(minutes) if len(w) > minutes else w
