"""A figure as PNG and SVG bytes from one layout: laid out and drawn once for the PNG, the SVG
drawn with the positions already found.

``Figure.savefig`` lays a constrained figure out afresh for every format, and draws it twice
for each (a dry draw for the layout, then the real one). :func:`render` lays it out once, in
the PNG's draw at ``savefig.dpi``; the positions are figure fractions, the same for the SVG
(72 units an inch), which is then drawn with the layout engine held. The PNG is written from
the drawn pixels (:func:`png_bytes`): the same pixels as matplotlib's PNG, of about its
size, in a third of the encoding time.
"""

from __future__ import annotations

import io
import struct
import zlib

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backend_bases import RendererBase
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from magfin.plotting.style import style

#: zlib level of the PNG.
PNG_COMPRESSION = 1
#: Rows of pixels :func:`png_bytes` copies and deflates at a time.
_PNG_ROWS = 64


def _obstacles(ax: Axes, renderer: RendererBase) -> list[Bbox]:
    """What a title at the top of ``ax`` may overlap: tick labels or a label on top, the
    y axis's offset text ("1e-3", drawn above the axes)."""
    boxes = []
    if (ax.xaxis.get_ticks_position() in ("top", "unknown")
            or ax.xaxis.get_label_position() == "top"):
        bb = ax.xaxis.get_tightbbox(renderer)
        if bb is not None:
            boxes.append(bb)
    off = ax.yaxis.offsetText
    if off.get_visible() and off.get_text():
        boxes.append(off.get_window_extent(renderer))
    return boxes


def lift_titles(fig: Figure, renderer: RendererBase) -> bool:
    """Move each title above what it overlaps at the top of its axes; True if one moved.

    magfin's style places titles at the top of the axes (``axes.titley = 1``) instead of
    searching every draw for tick labels above it, which costs a layout of the axes each
    time; this does that search once, after a draw, for the rare axes that need it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure drawn with ``renderer``.
    renderer : RendererBase
        Its renderer.

    Returns
    -------
    bool
        Whether a title moved (the figure must then be laid out and drawn again).
    """
    moved = False
    gap = 2.0 * fig.dpi / 72.0  # 2 pt between a lifted title and what it clears, in pixels
    for ax in fig.axes:
        # the centre, left and right titles (matplotlib names only the first publicly)
        titles = [t for t in (ax.title, getattr(ax, "_left_title", None),
                              getattr(ax, "_right_title", None))
                  if isinstance(t, Text) and t.get_text()]
        if not titles:
            continue
        boxes = _obstacles(ax, renderer)
        for title in titles:
            box = title.get_window_extent(renderer)
            hits = [b for b in boxes if b.overlaps(box)]
            if not hits:
                continue
            top = max(b.ymax for b in hits) + gap
            x, y = title.get_position()
            # the title's transform adds its pad: move its anchor by the overlap, in axes units
            (_, y0), (_, y1) = ax.transAxes.inverted().transform([(0, box.ymin), (0, top)])
            title.set_position((x, y + (y1 - y0)))
            moved = True
    return moved


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_bytes(rgba: np.ndarray, dpi: float) -> bytes:
    """A PNG file of an RGBA image (RGB when it is opaque), lossless.

    Each row unfiltered (PNG filter 0) and deflated at zlib level 1: a plot is mostly runs of
    one colour, which the deflate finds without a filter, so the file is the size of
    matplotlib's (Pillow's adaptive filters and level 6) in a third of the time.

    Parameters
    ----------
    rgba : ndarray of uint8, shape (height, width, 4)
        The pixels, top row first.
    dpi : float, 1/inch
        Resolution written into the file (pHYs).

    Returns
    -------
    bytes
    """
    height, width, _ = rgba.shape
    opaque = bool(np.all(rgba[..., 3] == 255))
    channels = 3 if opaque else 4
    # the rows with their filter byte (column 0: type 0), a block of rows at a time: the block
    # stays in cache between the copy and the deflate (the whole image at once costs twice)
    block = np.zeros((_PNG_ROWS, 1 + channels * width), dtype=np.uint8)
    pixels = block[:, 1:].reshape(_PNG_ROWS, width, channels)
    deflate = zlib.compressobj(PNG_COMPRESSION)
    parts = []
    for top in range(0, height, _PNG_ROWS):
        n = min(_PNG_ROWS, height - top)
        pixels[:n] = rgba[top:top + n, :, :channels]
        parts.append(deflate.compress(block[:n].data))
    parts.append(deflate.flush())
    per_metre = round(dpi / 0.0254)
    software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"
    return b"".join((
        b"\x89PNG\r\n\x1a\n",
        _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2 if opaque else 6, 0, 0, 0)),
        _chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
        _chunk(b"tEXt", b"Software\0" + software.encode("latin-1")),
        _chunk(b"IDAT", b"".join(parts)),
        _chunk(b"IEND", b"")))


def render(fig: Figure) -> tuple[bytes, bytes]:
    """The figure as PNG (at ``savefig.dpi``) and SVG, in magfin's style, from one layout; the
    same figure gives the same bytes (the SVG carries no date and salts its ids with a constant).

    The figure is left as it was (its canvas, dpi and layout engine).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    (bytes, bytes)
        The PNG and the SVG file.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.backends.backend_svg import FigureCanvasSVG

    canvas, dpi, engine = fig.canvas, fig.dpi, fig.get_layout_engine()
    with style():
        png_dpi = float(matplotlib.rcParams["savefig.dpi"])
        agg = FigureCanvasAgg(fig)
        try:
            fig.dpi = png_dpi
            agg.draw()  # runs the layout engine, then draws
            # a lifted title shrinks its axes in the new layout: lift again until clear
            for _ in range(4):
                if not lift_titles(fig, agg.get_renderer()):
                    break
                agg.draw()
            png = png_bytes(np.asarray(agg.buffer_rgba()), png_dpi)
            if engine is not None:
                fig.set_layout_engine("none")  # keep the positions just found
            svg = io.BytesIO()
            # the same figure gives the same file: no date, element ids from a fixed salt
            with matplotlib.rc_context({"svg.hashsalt": "magfin"}):
                FigureCanvasSVG(fig).print_svg(svg, metadata={"Date": None})
        finally:
            if engine is not None:
                fig.set_layout_engine(engine)
            fig.dpi = dpi
            fig.set_canvas(canvas)
    return png, svg.getvalue()
