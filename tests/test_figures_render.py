"""The PNG and SVG of a figure from one layout (magfin.plotting.render) against matplotlib's own
savefig, and the plain-text tick labels of log axes against matplotlib's mathtext ones."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET

import matplotlib
import numpy as np
import pytest
from matplotlib.backend_bases import RendererBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.ticker import LogFormatterSciNotation
from PIL import Image

from magfin.plotting.render import lift_titles, png_bytes, render
from magfin.plotting.style import PlainPowers, new_figure, plain_powers, style, styled

matplotlib.use("Agg")


@styled
def _figure(offset: bool = False) -> Figure:
    """Two constrained panels: a log axis, a legend outside, left titles, a mathtext label;
    with ``offset`` the right panel's y values need an offset text ("1e-7") above the axes."""
    fig = new_figure(6.0, 2.6)
    a, b = fig.subplots(1, 2)
    x = np.linspace(0.0, 10.0, 200)
    a.semilogy(x, 1e-3 + x**3, label="cubic")
    a.set_xlabel("time t (s)")
    a.set_ylabel("power (mm²/Hz)")
    a.set_title("(a) a log axis", loc="left")
    b.plot(x, (2.0 + np.sin(x)) * (1e-7 if offset else 1.0), label="sine")
    b.set_xlabel(r"$\Delta c / c$")
    b.set_title("(b) a long left title over the offset", loc="left")
    fig.legend(loc="outside lower center", ncols=2)
    return fig


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))


def test_png_is_matplotlibs_savefig_pixel_for_pixel() -> None:
    """One layout for both formats draws what savefig draws (it lays the figure out again for
    every format): the same pixels exactly, and of about the same file size."""
    fig = _figure()
    png, _ = render(fig)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png")
    ours, theirs = _pixels(png), _pixels(buf.getvalue())
    assert ours.shape == theirs.shape == (round(2.6 * 300), round(6.0 * 300), 4)
    assert np.array_equal(ours, theirs)
    # zlib level 1 without filters against Pillow's adaptive filters at level 6: within 30 %
    assert 0.7 < len(png) / len(buf.getvalue()) < 1.3


def test_svg_keeps_text_as_text_and_the_figure_size() -> None:
    fig = _figure()
    _, svg = render(fig)
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    assert root.get("width") == "432pt" and root.get("height") == "187.2pt"  # 6 x 2.6 in
    texts = "".join("".join(t.itertext()) for t in root.iter(f"{ns}text"))
    for words in ("time t (s)", "power (mm²/Hz)", "(a) a log axis", "cubic", "10⁰"):
        assert words in texts, words
    # the one mathtext label is drawn (its glyphs as text too), not dropped
    assert "Δ" in texts


def test_render_leaves_the_figure_as_it_was() -> None:
    fig = _figure()
    canvas, dpi, engine = fig.canvas, fig.dpi, fig.get_layout_engine()
    render(fig)
    assert fig.canvas is canvas and fig.dpi == dpi and fig.get_layout_engine() is engine


def test_a_figure_without_a_layout_engine_is_savefigs_too() -> None:
    fig = Figure(figsize=(3.0, 2.0))
    ax = fig.subplots()
    ax.plot([0.0, 1.0], [1.0, 0.0])
    ax.set_title("no layout", loc="left")
    png, svg = render(fig)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png")
    assert fig.get_layout_engine() is None
    assert np.array_equal(_pixels(png), _pixels(buf.getvalue()))
    assert b"no layout" in svg


def _drawn(fig: Figure) -> RendererBase:
    canvas = FigureCanvasAgg(fig)
    with style():
        canvas.draw()
    return canvas.get_renderer()


def test_a_title_is_lifted_over_the_offset_text() -> None:
    """Titles sit at the top of the axes (axes.titley = 1) unless something is there: with an
    offset text above the axes, the drawn title must clear it (it overlaps before the lift,
    so that the test can fail)."""
    fig = _figure(offset=True)
    ax = fig.axes[1]
    off = ax.yaxis.offsetText
    title = next(t for t in ax.get_children()
                 if isinstance(t, Text) and t.get_text() == ax.get_title(loc="left"))
    renderer = _drawn(fig)
    assert off.get_text() and ax.title.get_text() == ""
    assert title.get_window_extent(renderer).overlaps(off.get_window_extent(renderer))
    render(fig)
    renderer = _drawn(fig)
    assert not title.get_window_extent(renderer).overlaps(off.get_window_extent(renderer))
    assert not lift_titles(fig, renderer)  # nothing left to move


@pytest.mark.parametrize(("scale", "kw"), [("log", {}), ("symlog", {"linthresh": 1.0})])
def test_plain_powers_are_matplotlibs_labels_in_plain_text(scale: str, kw: dict[str, float]
                                                            ) -> None:
    """The labels matplotlib writes in mathtext, written with superscript digits and a minus
    sign; the same ticks labelled."""
    fig = Figure()
    ax = fig.subplots()
    ax.plot([0.01 if scale == "log" else -1e3, 1e3], [1.0, 2.0])
    ax.set_xscale(scale, **kw)
    fig.draw_without_rendering()
    mathtext = [t.get_text() for t in ax.get_xticklabels()]
    assert isinstance(ax.xaxis.get_major_formatter(), LogFormatterSciNotation)
    plain_powers(fig)
    assert isinstance(ax.xaxis.get_major_formatter(), PlainPowers)
    fig.draw_without_rendering()
    plain = [t.get_text() for t in ax.get_xticklabels()]
    sup = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")

    def by_hand(s: str) -> str:  # $\mathdefault{-10^{3}}$ -> −10³, $\mathdefault{0}$ -> 0
        body = s.removeprefix("$\\mathdefault{").removesuffix("}$")
        base, _, exp = body.partition("^{")
        return base.replace("-", "−") + exp.rstrip("}").translate(sup)

    assert len(plain) == len(mathtext) >= 4
    assert plain == [by_hand(s) for s in mathtext]
    assert all("$" not in s for s in plain)


@pytest.mark.parametrize("alpha", [255, 128])
@pytest.mark.parametrize("height", [37, 64, 129])  # within one block of rows, one, across three
def test_png_bytes_decode_to_the_pixels(alpha: int, height: int) -> None:
    rng = np.random.default_rng(3)
    rgba = rng.integers(0, 256, size=(height, 53, 4), dtype=np.uint8)
    rgba[..., 3] = alpha
    rgba[5, 7, 3] = 255
    image = Image.open(io.BytesIO(png_bytes(rgba, 300.0)))
    assert image.mode == ("RGB" if alpha == 255 and np.all(rgba[..., 3] == 255) else "RGBA")
    assert np.array_equal(np.asarray(image.convert("RGBA")), rgba)
    # pHYs is stored in whole pixels per metre: 300 dpi -> 11811 /m -> 299.9994 dpi
    assert image.info["dpi"] == pytest.approx((300.0, 300.0), abs=1e-3)


def test_the_same_figure_gives_the_same_files() -> None:
    # a report made twice is the same file for file (the section cache, a user's diff): the
    # SVG carries no date and its element ids (clip paths, images, markers) come from a fixed
    # salt, where matplotlib's default draws them at random on every save
    fig = _figure()
    fig.axes[0].imshow([[0.0, 1.0], [1.0, 0.0]], extent=(0, 1, 1e-3, 1e-2), aspect="auto")
    one, two = render(fig), render(_figure_with_image())
    assert one == two
    assert b"<dc:date>" not in one[1] and b'id="image' in one[1]


def _figure_with_image() -> Figure:
    fig = _figure()
    fig.axes[0].imshow([[0.0, 1.0], [1.0, 0.0]], extent=(0, 1, 1e-3, 1e-2), aspect="auto")
    return fig
