"""A user's own house FMU (FMI 2.0 co-simulation) in the building pools, through a variable map.

The pool speaks to every house model in pvcosim's names (:data:`HOUSE_INPUTS`,
:data:`HOUSE_OUTPUTS`); ``houses.fmu.variables`` maps any of them to the FMU's own names. The
FMU must take ``hvac_on`` and ``dhw_on`` (1 runs the unit at its full capacity for the step,
0 stops it: the pool's thermostat, lock-outs and commands decide) and give every output; the
other inputs are set where the FMU has them. With ``houses.fmu.set_parameters`` the
per-house parameters of :func:`pvcosim.houses.params.house_parameters` that the FMU has (after
the map) are set for each instance, so pvcosim's own FMU through this path is the built-in RC
model (tests/test_house_models.py checks they are equal).

The FMU is copied into pvcosim's cache under its content hash and unzipped there once, so the
user's folder is only read.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import shutil
import tempfile
from collections.abc import Mapping

import numpy as np

#: What the pool sets every step: the weather (:data:`pvcosim.houses.pool.WEATHER_INPUTS`),
#: the units' statuses and modes, the active occupants and the hot-water draw [L/min].
HOUSE_INPUTS = (
    "t_out_c", "rh_pct", "ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_mains_c",
    "sun_zenith_deg", "sun_azimuth_deg", "t_ground_c",
    "hvac_on", "hvac_mode", "dhw_on", "occupants", "dhw_draw_l_min",
)  # fmt: skip
#: Inputs the FMU must have.
REQUIRED_INPUTS = ("hvac_on", "dhw_on")
#: What the pool reads every step: powers as means over the step [kW, kvar], temperatures at
#: its end [C].
HOUSE_OUTPUTS = ("p_kw", "q_kvar", "p_hvac_kw", "p_dhw_kw", "t_zone_c", "t_tank_c")


def _model_description(path: str | os.PathLike):
    from fmpy import read_model_description

    return read_model_description(str(path))


def fmu_problems(path: str, variables: Mapping[str, str]) -> list[str]:
    """Every problem of a house FMU and its map, before minute 0 (empty when it fits)."""
    from pvcosim.userfiles import FMU_LIMIT_BYTES, UserFileError, check_regular

    p = pathlib.Path(path)
    try:
        check_regular(p, FMU_LIMIT_BYTES, "a house FMU")
    except FileNotFoundError:
        return [f"houses.fmu.path: no such file: {path}"]
    except (UserFileError, OSError) as exc:
        return [f"houses.fmu.path: {exc}"]
    try:
        md = _model_description(p)
    except Exception as exc:  # fmpy raises several kinds for a broken file
        return [f"houses.fmu.path: {path} is not an FMU: {exc}"]
    errors = []
    if not str(md.fmiVersion).startswith("2."):
        errors.append(f"houses.fmu.path: {p.name} is FMI {md.fmiVersion}, pvcosim takes FMI 2.0")
    if md.coSimulation is None:
        errors.append(f"houses.fmu.path: {p.name} has no co-simulation interface")
    by_name = {v.name: v for v in md.modelVariables}
    from pvcosim.houses.params import house_parameters

    known = set(HOUSE_INPUTS) | set(HOUSE_OUTPUTS) | set(house_parameters(0, np.array([1])))
    for k in variables:
        if k not in known:
            errors.append(f"houses.fmu.variables.{k}: not a pvcosim house input, output or "
                          "parameter")  # fmt: skip
    for k in HOUSE_OUTPUTS:
        name = variables.get(k, k)
        v = by_name.get(name)
        if v is None or v.causality != "output":
            errors.append(f"houses.fmu.variables.{k}: {p.name} has no output {name!r}")
    for k in REQUIRED_INPUTS:
        name = variables.get(k, k)
        v = by_name.get(name)
        if v is None or v.causality != "input":
            errors.append(f"houses.fmu.variables.{k}: {p.name} has no input {name!r}")
    return errors


def cached_copy(path: str | os.PathLike) -> pathlib.Path:
    """The FMU copied into ``$PVCOSIM_CACHE/fmus/user-<sha12>.fmu`` (atomic, reused)."""
    from pvcosim.houses.build import cache_dir

    src = pathlib.Path(path)
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:12]
    target = cache_dir() / f"user-{digest}.fmu"
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, part = tempfile.mkstemp(dir=target.parent, prefix=".user-")
        os.close(fd)
        shutil.copyfile(src, part)
        os.replace(part, target)
    return target


class MappedFmuSet:
    """A user's house FMU, one instance per house, in pvcosim's names.

    Parameters
    ----------
    path : path
        The FMU.
    house_ids : numpy.ndarray
        The houses, one instance each.
    params : dict[str, numpy.ndarray]
        :func:`pvcosim.houses.params.house_parameters` of these houses.
    variables : dict[str, str]
        pvcosim's name -> the FMU's.
    set_parameters : bool
        Set every parameter of ``params`` the FMU has.
    """

    output_names = HOUSE_OUTPUTS

    def __init__(self, path, house_ids, params, variables: Mapping[str, str],
                 set_parameters: bool) -> None:  # fmt: skip
        from pvcosim.houses.fmu_set import HouseFmuSet

        problems = fmu_problems(str(path), variables)
        if problems:
            raise ValueError("; ".join(problems))
        local = cached_copy(path)
        md = _model_description(local)
        causality = {v.name: v.causality for v in md.modelVariables}
        name = lambda k: variables.get(k, k)  # noqa: E731
        values = {}
        if set_parameters:
            for k, v in params.items():
                if causality.get(name(k)) == "parameter":
                    values[name(k)] = v
        self._inner = HouseFmuSet(local, house_ids, values)
        self._in = {k: name(k) for k in HOUSE_INPUTS if causality.get(name(k)) == "input"}
        self._out = {k: name(k) for k in HOUSE_OUTPUTS}

    def __len__(self) -> int:
        return len(self._inner)

    def step(self, k: int, inputs: Mapping[str, np.ndarray], step_s: float = 60.0):
        """:meth:`pvcosim.houses.fmu_set.HouseFmuSet.step` in pvcosim's names."""
        out = self._inner.step(k, {self._in[n]: v for n, v in inputs.items() if n in self._in},
                               step_s)  # fmt: skip
        return {k: out[n] for k, n in self._out.items()}

    def get_states(self) -> list[bytes]:
        return self._inner.get_states()

    def set_states(self, states: list[bytes]) -> None:
        self._inner.set_states(states)

    def close(self) -> None:
        self._inner.close()
