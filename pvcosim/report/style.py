"""What every pvcosim figure shares: its style (:data:`STYLE`, set by :func:`pyplot`), its
colours, the ANSI limits, and its files (:func:`save_figure`: PNG at :data:`DPI`, SVG and PDF,
each the same file for the same figure).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

#: Resolution of the PNG files [dots per inch].
DPI = 200
#: The file formats :func:`save_figure` writes: PNG (raster, :data:`DPI`), SVG and PDF (vector).
FORMATS = ("png", "svg", "pdf")

#: Colours of the quantities every figure shares (Okabe-Ito, colour-blind safe).
COLORS = {
    "bus6": "#0072B2",
    "bus33": "#D55E00",
    "load": "#0072B2",
    "pv": "#E69F00",
    "up": "#D55E00",
    "down": "#0072B2",
    "up_used": "#8B1A00",
    "down_used": "#002F6C",
    "band": "#009E73",
    "tap": "#555555",
    "ref": "#222222",
    "temp": "#CC79A7",
    "aborted": "#B22222",
}
#: One colour per case, the same in every cross-case figure.
CASE_COLORS = {
    "case1": "#000000",
    "case2": "#E69F00",
    "case3": "#0072B2",
    "case4": "#009E73",
    "case5": "#CC79A7",
}
#: ANSI C84.1 range A service voltage limits [p.u.].
ANSI_PU = (0.95, 1.05)

#: matplotlib settings of every pvcosim figure (fonts, sizes, grid, colours, resolution).
STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.0,
    "legend.framealpha": 0.9,
    "legend.edgecolor": "0.8",
    "figure.constrained_layout.use": True,
    "savefig.dpi": DPI,
    "svg.fonttype": "none",  # text stays text in SVG
    "svg.hashsalt": "pvcosim",  # the same ids every time: files differ only when figures do
    "pdf.fonttype": 42,  # TrueType: editable text in PDF
}


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend with :data:`STYLE` and the
    Okabe-Ito colour cycle set (imported only when drawing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from cycler import cycler

    plt.rcParams.update(STYLE)
    plt.rcParams["axes.prop_cycle"] = cycler(
        color=["#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#000000"]
    )
    return plt


def parse_formats(text: str | Iterable[str] | None) -> tuple[str, ...]:
    """``"png,svg,pdf"`` (or a list of them) -> ``("png", "svg", "pdf")``.

    Parameters
    ----------
    text : str or iterable of str, optional
        Comma-separated formats of :data:`FORMATS`; None or empty: PNG only.

    Returns
    -------
    tuple of str
        The formats, in the order given, each once.

    Raises
    ------
    ValueError
        If a format is not one of :data:`FORMATS`.
    """
    if text is None:
        return ("png",)
    items = text.split(",") if isinstance(text, str) else list(text)
    out: list[str] = []
    for item in items:
        f = item.strip().lower().lstrip(".")
        if not f:
            continue
        if f not in FORMATS:
            raise ValueError(f"unknown figure format {item!r} (known: {', '.join(FORMATS)})")
        if f not in out:
            out.append(f)
    return tuple(out) or ("png",)


#: File metadata that would change with every drawing, left out (the same figure, the same file).
_NO_DATE = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}


def save_figure(
    fig, path: str | Path, formats: Iterable[str] = ("png",), note: str | None = None
) -> list[Path]:
    """Write a figure in every format asked for and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        The file to write, its suffix replaced by each format's (``fig08_voltage.png`` ->
        ``fig08_voltage.svg``, ...).
    formats : iterable of str
        Of :data:`FORMATS`: ``png`` at :data:`DPI`, ``svg`` and ``pdf`` as vector graphics.
    note : str, optional
        A line drawn in red above the figure (the "aborted at minute k" of an aborted run).

    Returns
    -------
    list of Path
        The files written, one per format.
    """
    import matplotlib.pyplot as plt

    if note:
        old = fig.get_suptitle()
        fig.suptitle(note + (f"\n{old}" if old else ""), color=COLORS["aborted"],
                     fontsize=STYLE["axes.titlesize"], fontweight="bold")  # fmt: skip
    base = Path(path)
    paths = []
    for f in parse_formats(list(formats)):
        p = base.with_suffix(f".{f}")
        fig.savefig(p, format=f, dpi=DPI, metadata=_NO_DATE[f])
        paths.append(p)
    plt.close(fig)
    return paths
