"""Where the shipped data folders are: ``deploy`` (scenarios, compose files, Zenoh
configurations, feeders, weather) and ``fmus`` (the C sources of the house FMU, the stepper
and the EnergyPlus test house).

They are data, never imported as code: in a source checkout they lie beside the package
folder (``<checkout>/deploy``), in an installed package inside it
(``site-packages/pvcosim/deploy``, pyproject.toml's package-dir).
"""

from __future__ import annotations

from pathlib import Path

#: The data folders this finds.
FOLDERS = ("deploy", "fmus")


def data_dir(name: str) -> Path:
    """The folder of shipped data ``name`` (one of :data:`FOLDERS`).

    Parameters
    ----------
    name : str
        ``"deploy"`` or ``"fmus"``.

    Returns
    -------
    Path
        ``<package>/<name>`` in an installed package, else ``<checkout>/<name>``.

    Examples
    --------
    >>> (data_dir("deploy") / "scenarios" / "case1.toml").is_file()
    True
    """
    if name not in FOLDERS:
        raise ValueError(f"unknown data folder {name!r} (known: {', '.join(FOLDERS)})")
    here = Path(__file__).resolve().parent
    for folder in (here / name, here.parent / name):
        if folder.is_dir():
            return folder
    raise FileNotFoundError(f"pvcosim's data folder {name!r} is neither in {here} nor beside it")
