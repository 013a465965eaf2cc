"""One consistent style for every figure: sizes of a paper column/page, fonts, colours, units."""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar, cast

import matplotlib
from cycler import cycler
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import Formatter, LogFormatterMathtext

#: Widths (inches) of one column and of a full page of a two-column paper.
COLUMN = 3.5
PAGE = 7.2

#: Colours of the three initial conditions / ratios / cases shown side by side in a figure.
CYCLE = ("#1b6ca8", "#d1495b", "#2e933c", "#edae49", "#66499e")
REFERENCE = "0.25"
SADDLE = "#d1495b"
CENTER = "#1b6ca8"

RC: dict[str, Any] = {
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    # titles at the top of the axes, not searched for above tick labels at every draw (a
    # layout of the axes each time); magfin.plotting.render.lift_titles does it once
    "axes.titley": 1.0,
    "legend.fontsize": 7,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "lines.linewidth": 1.0,
    "axes.linewidth": 0.6,
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.35,
    "savefig.dpi": 300,
    "figure.dpi": 150,
    "svg.fonttype": "none",
    "axes.prop_cycle": cycler(color=list(CYCLE)),
}


@contextmanager
def style() -> Iterator[None]:
    """Apply magfin's style inside a ``with`` block (no global state changed after it).

    Yields
    ------
    None
    """
    with matplotlib.rc_context(RC):  # type: ignore[arg-type]
        yield


def new_figure(width: float = PAGE, height: float = 3.0, **kw: Any) -> Figure:
    """A Figure of the given size (inches) in magfin's style; not registered with pyplot.

    Parameters
    ----------
    width, height : float, inch
        Figure size.
    **kw : Any
        Other options of :class:`matplotlib.figure.Figure`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style():
        fig = Figure(figsize=(width, height), layout="constrained", **kw)
    return fig


MM = 1e3  # metres -> millimetres for axes


_SUPERSCRIPT = str.maketrans("0123456789-+", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺")


def superscript(exponent: str) -> str:
    """An exponent as plain-text superscript ("-3" -> "⁻³"), or as mathtext when it has
    characters without a superscript form ("2.5" -> "$^{2.5}$").

    Plain text costs a font lookup; each mathtext string costs a parse by every renderer
    (four parses for a PNG and an SVG), a third of the drawing time of a figure with many.

    Parameters
    ----------
    exponent : str
        The exponent as written.

    Returns
    -------
    str
    """
    if re.fullmatch(r"[-+]?[0-9]+", exponent):
        return exponent.translate(_SUPERSCRIPT)
    return f"$^{{{exponent}}}$"


def _plain_power(label: str) -> str:
    """A log axis's mathtext tick label as plain text: ``$\\mathdefault{-10^{3}}$`` -> "−10³";
    labels of any other form are left as they are."""
    m = re.fullmatch(r"\$\\mathdefault\{(.*)\}\$", label)
    if m is None:
        return label
    body = m.group(1).replace(r"\times", "×")
    body = re.sub(r"\^\{([-+]?[0-9]+)\}", lambda e: e.group(1).translate(_SUPERSCRIPT), body)
    if re.search(r"[\\{}^_$]", body):
        return label
    return body.replace("-", "−")


class PlainPowers(Formatter):
    """A log (or symlog) axis's tick labels as plain text, 10⁻³ instead of mathtext's
    10^{-3}: the same labels, without a mathtext parse for each one in every renderer.

    Parameters
    ----------
    inner : LogFormatterMathtext
        The formatter whose labels are rewritten (it still decides which ticks are labelled).
    """

    def __init__(self, inner: LogFormatterMathtext) -> None:
        self.inner = inner

    def set_axis(self, axis: Axis | None) -> None:  # type: ignore[override]
        """Set the axis of this formatter and of the one it rewrites.

        Parameters
        ----------
        axis : Axis or None
            The axis.
        """
        self.axis = axis
        self.inner.set_axis(axis)

    def set_locs(self, locs: Sequence[float]) -> None:
        """Pass the tick locations on to the formatter rewritten.

        Parameters
        ----------
        locs : sequence of float
            Tick locations, in data units.
        """
        self.inner.set_locs(locs)

    def __call__(self, x: float, pos: int | None = None) -> str:
        """The label of the tick at ``x``.

        Parameters
        ----------
        x : float
            Tick location, in data units.
        pos : int or None
            Its position among the ticks.

        Returns
        -------
        str
        """
        return _plain_power(self.inner(x, pos))

    def format_data(self, value: float) -> str:
        """``value`` as the formatter rewritten writes it, as plain text.

        Parameters
        ----------
        value : float
            In data units.

        Returns
        -------
        str
        """
        return _plain_power(self.inner.format_data(value))


def plain_powers(fig: Figure) -> Figure:
    """Give every log axis of ``fig`` :class:`PlainPowers` tick labels; return ``fig``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            major, minor = axis.get_major_formatter(), axis.get_minor_formatter()
            if isinstance(major, LogFormatterMathtext):
                axis.set_major_formatter(PlainPowers(major))
            if isinstance(minor, LogFormatterMathtext):
                axis.set_minor_formatter(PlainPowers(minor))
    return fig


F = TypeVar("F", bound=Callable[..., Figure])


def styled(fn: F) -> F:
    """Run a plot function inside :func:`style`, so that text drawn after the figure is made
    (labels, annotations, legends) gets magfin's sizes too, not matplotlib's defaults; its log
    axes get :func:`plain_powers` tick labels.

    Parameters
    ----------
    fn : callable
        A function that returns a Figure.

    Returns
    -------
    callable
        ``fn`` run inside :func:`style`.
    """
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Figure:
        with style():
            return plain_powers(fn(*args, **kwargs))
    return cast(F, wrapper)
