"""PNG figures of an analysed run (paper Figs. 6-8 style), the overlay of a scenario's runs and the verdict bars.

Time axes start at t = 0 (the scenario proper) unless the warm-up is asked for; each event is a dotted line labelled
with what changed (``L_Th 0.53 mH``, ``150 % load``), trips a dashed red line; below the full view, a zoomed panel of
+-2 fundamental cycles around each event. Legends sit outside the data, every axis has its unit. Figures are drawn on
:class:`matplotlib.figure.Figure` objects and rendered with the Agg backend: no GUI, no pyplot global state.

The layout is fixed in inches (:func:`_grids`: margins for the labels, a right margin sized to the longest legend
entry) rather than solved by constrained layout, which measured every tick label's extent on each save and took half
of a figure's time; titles are placed at the top of their axes (``y=1.0``: no axis has tick labels above, so the
automatic placement, which measures the axes' tick labels again, has nothing to avoid).

Drawing is then mostly matplotlib's work per artist; :func:`_save` trims what adds no pixel: each linear axis gets only
the ticks inside its view (:class:`_InView`), the tick labels are kept out of the layout measurement where nothing is
placed by it (:func:`_settle_ticks`), text is drawn by :class:`_Renderer` and the PNG is encoded by :func:`_write_png`.
Event lines are one collection per style. The figures are matplotlib's own ``savefig`` of them to the pixel (tested).
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import XAxis
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg, get_hinting_flag
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.ft2font import RenderMode
from matplotlib.patches import Patch
from matplotlib.ticker import AutoLocator, FuncFormatter, LogLocator
from matplotlib.transforms import ScaledTranslation

from .events import segment_text
from .pipeline import RunAnalysis, SegmentResult

__all__ = ["ZOOM_CYCLES", "overlay_figure", "overlay_plot", "power_figure", "power_plot", "spectrum_figure",
           "spectrum_plot", "tracking_figure", "tracking_plot", "verdict_figure"]

DPI = 120
#: zlib level of the PNGs: level 1 writes them 2-3x faster than the default 6, files ~1.5x larger.
PNG_COMPRESSION = 1
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Margins of every figure, inches: left (tick labels and y label), bottom (x label), between stacked axes sharing x.
_LEFT_IN, _BOTTOM_IN, _GAP_IN = 0.9, 0.6, 0.22
_XLABEL_IN, _YLABEL_IN = 0.26, 0.5  # axis labels from their axes: past the tick labels (4-5 digits at 10 pt)
_CHAR_IN = 0.056  # width of one character of a "small" legend entry, inches (DejaVu Sans at 8.3 pt, on average)
#: Half-width of the zoomed panels around an event, fundamental cycles.
ZOOM_CYCLES = 2.0
#: Log-axis tick labels as plain numbers (0.001 .. 100): the default's mathtext took a third of a spectrum figure.
_PLAIN = FuncFormatter(lambda value, _pos: f"{value:g}")
_LEGEND: dict[str, Any] = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0,
                           "fontsize": "small"}


@dataclass(frozen=True)
class _Event:
    t: float
    text: str


def _events(analysis: RunAnalysis, warmup: bool) -> list[_Event]:
    """Return the event times with their labels; the end of the warm-up (t = 0) only when the warm-up is drawn."""
    out = []
    for segment in analysis.segments[1:]:
        if segment.plan.events:
            out.append(_Event(segment.t_start, segment_text(segment.plan, analysis.params.s_rated)))
        elif warmup and not segment.plan.warmup:
            out.append(_Event(segment.t_start, "t = 0 (end of warm-up)"))
    return out


def _shown(analysis: RunAnalysis, warmup: bool) -> np.ndarray:
    """Mask of the samples drawn: from t = 0 unless the warm-up is asked for (a run without one starts at 0)."""
    t = analysis.run.t
    return np.ones(t.shape, dtype=bool) if warmup else t >= -0.5 * analysis.run.ts


def _mark(ax: Axes, events: list[_Event], trips: list[float], label: bool) -> None:
    """Draw events (dotted) and trips (dashed red) as vertical lines across ``ax``, labelled above it if ``label``."""
    across = ax.get_xaxis_transform()  # x in data, y in axes fraction
    if events:
        ax.vlines([e.t for e in events], 0.0, 1.0, transform=across, colors="0.4", linestyles=":", linewidth=1.0)
    if trips:
        ax.vlines(trips, 0.0, 1.0, transform=across, colors="tab:red", linestyles="--", linewidth=1.0)
    if label:
        above = across + ScaledTranslation(2 / 72, 2 / 72, ax.figure.dpi_scale_trans)  # 2 pt up and right
        for event in events:
            ax.text(event.t, 1.0, event.text, transform=above, fontsize="small", rotation=20, ha="left", va="bottom")
        for t in trips:
            ax.text(t, 1.0, "trip", transform=above, fontsize="small", color="tab:red", ha="left", va="bottom")


def _place_labels(fig: Figure, xlabel_in: float) -> None:
    """Put every axis label a fixed distance from its axes, below the x and left of the y tick labels.

    Placed automatically, each label measures the tick labels of every axes sharing its axis, on every draw;
    ``xlabel_in`` is the x labels' distance below their axes, inches.
    """
    for ax in fig.axes:
        below = ax.transAxes + ScaledTranslation(0.0, -xlabel_in, fig.dpi_scale_trans)
        left = ax.transAxes + ScaledTranslation(-_YLABEL_IN, 0.0, fig.dpi_scale_trans)
        ax.xaxis.set_label_coords(0.5, 0.0, transform=below)
        ax.yaxis.set_label_coords(0.0, 0.5, transform=left)


class _InView(AutoLocator):
    """:class:`~matplotlib.ticker.AutoLocator` without its locations outside the view.

    matplotlib builds a tick (five artists) for each location a locator returns, one or two past either end of the
    view among them, and leaves those out when drawing: the drawn ticks are the same.
    """

    def __call__(self) -> Sequence[float]:
        ticks = np.asarray(super().__call__())
        if self.axis is None:
            return cast(Sequence[float], ticks)
        low, high = sorted(self.axis.get_view_interval())
        slack = 1e-9 * (high - low)  # wider than the 1e-10 of the view within which matplotlib draws an end tick
        return cast(Sequence[float], ticks[(ticks >= low - slack) & (ticks <= high + slack)])  # an array, as its own


def _settle_ticks(fig: Figure) -> None:
    """Give the linear axes :class:`_InView` and build their major ticks now, the labels out of layout measurement.

    Before drawing an axis, matplotlib measures every tick label in the layout to place the offset text (``1e3``,
    ``+0.5``) below those of an x axis; a y axis places its own without them. Only an x axis with an offset text keeps
    its labels in; the ticks are made here because one made while drawing does not copy that setting.
    """
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if type(axis.get_major_locator()) is AutoLocator:
                axis.set_major_locator(_InView())
            locs = axis.get_majorticklocs()  # settles autoscaling: the view is the drawn one from here on
            formatter = axis.get_major_formatter()
            formatter.set_locs(list(locs))
            measured = isinstance(axis, XAxis) and bool(formatter.get_offset())
            for tick in axis.get_major_ticks(len(locs)):
                tick.label1.set_in_layout(measured)


class _Renderer(RendererAgg):
    """Agg renderer drawing text glyph by glyph as matplotlib's, setting a font's size once for a run of its glyphs.

    matplotlib 3.11 sets the size before every glyph, after which FreeType runs the font's hinting set-up again for
    the next one: a third of the time of a figure's text. The rotation matrix is also built once per string.
    """

    def _draw_text_glyphs_and_boxes(self, gc: Any, x: float, y: float, angle: float,
                                    glyphs: Iterable[tuple[Any, ...]], boxes: Sequence[Any]) -> None:
        cos, sin = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        flags = get_hinting_flag()
        antialiased = gc.get_antialiased()
        mode = RenderMode.NORMAL if antialiased else RenderMode.MONO
        sized: tuple[Any, float] | None = None
        turns: dict[tuple[float, float], np.ndarray] = {}
        for font, size, glyph_index, slant, extend, dx, dy in glyphs:  # dy is upwards
            if sized is None or sized[0] is not font or sized[1] != size:
                font.set_size(size, self.dpi)
                sized = (font, size)
            if (slant, extend) not in turns:
                turns[slant, extend] = (0x10000 * np.array([[cos, -sin], [sin, cos]])
                                        @ [[extend, extend * slant], [0, 1]]).round().astype(int)
            font._set_transform(turns[slant, extend], [round(0x40 * (x + dx * cos - dy * sin)),  # FreeType's y is up
                                                       round(0x40 * (self.height - y + dx * sin + dy * cos))])
            bitmap = font._render_glyph(glyph_index, flags, mode)
            buffer = bitmap.buffer
            if not antialiased:
                buffer *= 0xff
            self._renderer.draw_text_image(buffer, bitmap.left, int(self.height) - bitmap.top + buffer.shape[0], 0, gc)
        if boxes:  # mathtext's rules
            super()._draw_text_glyphs_and_boxes(gc, x, y, angle, (), boxes)  # type: ignore[no-untyped-call]


class _Canvas(FigureCanvasAgg):
    """Agg canvas drawing with :class:`_Renderer`."""

    def get_renderer(self) -> _Renderer:
        width, height = self.get_width_height(physical=True)
        key = (width, height, self.figure.dpi)
        if self._lastKey != key:  # as FigureCanvasAgg's: one renderer per size
            self.renderer = _Renderer(width, height, self.figure.dpi)
            self._lastKey = key
        return cast(_Renderer, self.renderer)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def _write_png(rgba: np.ndarray, path: Path) -> None:
    """Write an (h, w, 4) uint8 image as an 8-bit RGBA PNG, each row stored as its difference from the row above.

    That filter ("up") leaves the plain backgrounds zeros, which deflate at :data:`PNG_COMPRESSION` packs fast;
    Pillow's encoder, which ``savefig`` uses, tries all five filters on every row, most of its time.
    """
    height, width, _ = rgba.shape
    rows = rgba.reshape(height, 4 * width)
    raw = np.empty((height, 1 + 4 * width), np.uint8)
    raw[:, 0] = 2  # the filter of each row: "up"
    raw[0, 1:] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=raw[1:, 1:])  # modulo 256, as PNG's filters
    ppm = round(DPI / 0.0254)
    path.write_bytes(_PNG_SIGNATURE + _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
                     + _chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1))  # pixels per metre: the DPI
                     + _chunk(b"IDAT", zlib.compress(raw.data, PNG_COMPRESSION)) + _chunk(b"IEND", b""))


def _save(fig: Figure, path: Path, xlabel_in: float = _XLABEL_IN) -> Path:
    _place_labels(fig, xlabel_in)
    fig.set_dpi(DPI)
    _settle_ticks(fig)
    canvas = _Canvas(fig)
    canvas.draw()
    _write_png(np.asarray(canvas.buffer_rgba()), path)
    return path


def _legend_in(labels: list[str]) -> float:
    """Right margin for a legend of ``labels`` beside the axes (line handle and padding included), inches."""
    return 0.2 + 0.75 + _CHAR_IN * max((len(label) for label in labels), default=0)


def _grids(fig: Figure, rows: int, *, right_in: float, top_in: float, bottom_in: float = _BOTTOM_IN, zoom: int = 0,
           zoom_share: float = 0.0) -> tuple[list[Axes], list[Axes]]:
    """Add ``rows`` stacked axes sharing x and, below them, a row of ``zoom`` panels sharing y; return both lists.

    Parameters
    ----------
    fig : Figure
    rows : int
        Stacked axes (the last one carries the x tick labels).
    right_in, top_in : float
        Right margin (the legends) and top margin (titles, event labels) of the stacked axes, inches.
    bottom_in : float
        Bottom margin (the x label and tick labels), inches.
    zoom : int
        Panels in the bottom row (none: the stacked axes fill the figure).
    zoom_share : float
        Share of the height below ``top_in`` given to the bottom row and the gap above it.
    """
    width, height = fig.get_size_inches()
    split = bottom_in + zoom_share * (height - top_in - bottom_in) if zoom else bottom_in
    block = height - top_in - split
    main = fig.add_gridspec(rows, 1, left=_LEFT_IN / width, right=1 - right_in / width, top=1 - top_in / height,
                            bottom=split / height, hspace=_GAP_IN * rows / max(block - _GAP_IN * (rows - 1), 1e-3))
    stacked = list(main.subplots(sharex=True, squeeze=False)[:, 0])
    panels: list[Axes] = []
    if zoom:
        # the gap above the panels holds the stacked axes' x label and the panels' titles
        lower = fig.add_gridspec(1, zoom, left=_LEFT_IN / width, right=1 - 0.2 / width,
                                 top=(split - 1.0) / height, bottom=bottom_in / height, wspace=0.08)
        panels = list(lower.subplots(sharey=True, squeeze=False)[0])
    return stacked, panels


def _title(analysis: RunAnalysis) -> str:
    controller = analysis.controller or "controller unknown"
    return f"{analysis.label} ({controller})"


def _zoom_row(axes: list[Axes], analyses: list[RunAnalysis], events: list[_Event], reference: bool) -> None:
    """One panel of +-ZOOM_CYCLES cycles around each event: i_inv of every run (and the first run's i_ref)."""
    if not events:
        return
    half = ZOOM_CYCLES / analyses[0].params.f0
    for ax, event in zip(axes, events, strict=True):
        for i, analysis in enumerate(analyses):
            run = analysis.run
            near = (run.t >= event.t - half) & (run.t <= event.t + half)
            if reference and i == 0:
                ax.plot(1e3 * (run.t[near] - event.t), run.i_ref[near], color="k", linestyle="--", linewidth=0.8)
            ax.plot(1e3 * (run.t[near] - event.t), run.i_inv[near], linewidth=0.8)
        ax.axvline(0.0, color="0.4", linestyle=":", linewidth=1.0)
        ax.set_title(f"{event.text} (t = {event.t:.3f} s)", fontsize="small", y=1.0)
        ax.set_xlabel("time from event (ms)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("current (A)")


def tracking_plot(analysis: RunAnalysis, *, warmup: bool = False) -> Figure:
    """Draw i_inv with i_ref and the tracking error over the run, and a zoom around each event; return the figure."""
    run = analysis.run
    shown = _shown(analysis, warmup)
    events = _events(analysis, warmup)
    fig = Figure(figsize=(12, 8.5 if events else 6))
    (ax_i, ax_e), zooms = _grids(fig, 2, right_in=_legend_in(["i_ref", "i_inv"]), top_in=0.85, zoom=len(events),
                                 zoom_share=1.0 / 3.2)
    t = run.t[shown]
    ax_i.plot(t, run.i_ref[shown], color="tab:orange", linewidth=1.0, label="i_ref")
    ax_i.plot(t, run.i_inv[shown], color="tab:blue", linewidth=0.8, label="i_inv")
    ax_i.set_ylabel("current (A)")
    ax_i.legend(**_LEGEND)
    ax_i.set_title(f"{_title(analysis)}: output current and reference", pad=28, y=1.0)
    ax_e.plot(t, run.i_ref[shown] - run.i_inv[shown], color="tab:green", linewidth=0.8)
    ax_e.set_ylabel("error i_ref - i_inv (A)")
    ax_e.set_xlabel("time t (s)")
    trips = [trip.t for trip in analysis.trips]
    for ax, label in ((ax_i, True), (ax_e, False)):
        _mark(ax, events, trips, label)
        ax.grid(True, alpha=0.3)
        ax.set_xlim(float(t[0]), float(t[-1] + run.ts))
    _zoom_row(zooms, [analysis], events, reference=True)
    return fig


def tracking_figure(analysis: RunAnalysis, path: Path, *, warmup: bool = False) -> Path:
    """Write :func:`tracking_plot` to ``path`` (PNG); return the path."""
    return _save(tracking_plot(analysis, warmup=warmup), path)


def power_figure(analysis: RunAnalysis, path: Path, *, warmup: bool = False) -> Path:
    """Write :func:`power_plot` to ``path`` (PNG); return the path."""
    return _save(power_plot(analysis, warmup=warmup), path)


def power_plot(analysis: RunAnalysis, *, warmup: bool = False) -> Figure:
    """Draw per-cycle P and Q with their set-points (top) and v_pcc (bottom), from t = 0 unless ``warmup``."""
    run = analysis.run
    shown = _shown(analysis, warmup)
    fig = Figure(figsize=(12, 6))
    (ax_p, ax_v), _ = _grids(fig, 2, right_in=_legend_in(["P_ref"]), top_in=0.85)
    first = True
    for segment in analysis.segments:
        if segment.plan.warmup and not warmup:
            continue
        pw = segment.power
        if len(pw):
            ax_p.step(pw.t_start, pw.p_w / 1e3, where="post", color="tab:blue", label="P" if first else None)
            ax_p.step(pw.t_start, pw.q_var / 1e3, where="post", color="tab:purple", label="Q" if first else None)
        bounds = [segment.t_start, segment.t_end]
        if segment.plan.p_ref_w is not None:
            ax_p.plot(bounds, [segment.plan.p_ref_w / 1e3] * 2, color="tab:blue", linestyle="--", linewidth=1.0,
                      label="P_ref" if first else None)
        if segment.plan.q_ref_var is not None:
            ax_p.plot(bounds, [segment.plan.q_ref_var / 1e3] * 2, color="tab:purple", linestyle="--", linewidth=1.0,
                      label="Q_ref" if first else None)
        first = False
    ax_p.set_ylabel("P (kW), Q (kvar) per cycle")
    ax_p.legend(**_LEGEND)
    ax_p.set_title(f"{_title(analysis)}: power output and PCC voltage", pad=28, y=1.0)
    t = run.t[shown]
    ax_v.plot(t, run.v_pcc[shown], color="tab:red", linewidth=0.8)
    ax_v.set_ylabel("v_pcc (V)")
    ax_v.set_xlabel("time t (s)")
    events, trips = _events(analysis, warmup), [trip.t for trip in analysis.trips]
    for ax, label in ((ax_p, True), (ax_v, False)):
        _mark(ax, events, trips, label)
        ax.grid(True, alpha=0.3)
        ax.set_xlim(float(t[0]), float(t[-1] + run.ts))
    return fig


def spectrum_figure(analysis: RunAnalysis, segment: SegmentResult, path: Path) -> Path | None:
    """Write :func:`spectrum_plot` to ``path`` (PNG); return the path, or None without harmonic windows."""
    fig = spectrum_plot(analysis, segment)
    return None if fig is None else _save(fig, path)


def spectrum_plot(analysis: RunAnalysis, segment: SegmentResult) -> Figure | None:
    """Draw the harmonic groups of a segment in % of rated current with the IEEE 519 limits; None without windows.

    The title says when a window is shorter than the IEC 61000-4-7 window (``window_cycles`` of the analysis
    settings, 12 at 60 Hz): its groups are then not the standard's.
    """
    if segment.harmonics is None:
        return None
    config = analysis.config
    orders = np.arange(1, config.max_order + 1)
    pct = 100.0 * segment.harmonics.groups_a[1:] / analysis.params.i_rated_rms
    limits = np.array([np.nan] + [config.harmonic_limit_pct(h) for h in orders[1:]])
    fig = Figure(figsize=(12, 4.8))
    (ax,), _ = _grids(fig, 1, right_in=_legend_in(["harmonic group (red: over its limit)"]), top_in=0.6)
    colours = ["tab:blue"] + ["tab:red" if p > lim else "tab:green" for p, lim in zip(pct[1:], limits[1:], strict=True)]
    # the bars as one collection: 50 Rectangle artists cost more to build and draw than the rest of the figure
    heights = np.maximum(pct, 1e-6)
    bars = [((h - 0.35, 1e-9), (h - 0.35, v), (h + 0.35, v), (h + 0.35, 1e-9))
            for h, v in zip(orders, heights, strict=True)]
    ax.add_collection(PolyCollection(bars, facecolors=colours, edgecolors="none"))
    ax.step(orders, limits, where="mid", color="k", linestyle="--", linewidth=1.0, label="IEEE 519 limit")
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(_PLAIN)
    ax.set_ylim(1e-3, 200)
    ax.set_xlabel(f"harmonic order h (f = h x {analysis.params.f0:g} Hz)")
    ax.set_ylabel("harmonic group current (% of rated RMS)")
    h = segment.harmonics
    thd = "n/a" if h.thd_pct is None else f"{h.thd_pct:.2f} %"
    short = [w for w in segment.windows if not w.compliant]
    iec = f"the IEC 61000-4-7 window of {config.window_cycles} cycles"
    window = (f"short window ({' + '.join(str(w.cycles) for w in short)} cycles of {len(segment.windows)} "
              f"window(s)): not {iec}, non-IEC" if short else f"{len(segment.windows)} x {iec}")
    ax.set_title(
        f"{_title(analysis)}, segment {segment.plan.index} ({segment_text(segment.plan, analysis.params.s_rated)}, "
        f"{segment.t_start:.3f}-{segment.t_end:.3f} s): THD {thd}, TDD {h.tdd_pct:.2f} %, "
        f"limits {'pass' if h.limits_pass else 'FAIL'}\n{window}", y=1.0
    )
    ax.legend(handles=[*ax.get_lines(), Patch(color="tab:blue", label="harmonic group (red: over its limit)")],
              **_LEGEND)
    ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))  # 2 and 5 x each decade: a quarter of the default grid
    ax.grid(True, which="both", alpha=0.3)
    return fig


def overlay_plot(analyses: list[RunAnalysis], *, title: str | None = None, warmup: bool = False) -> Figure:
    """Draw runs of one scenario on one time axis (i_inv, error, per-cycle P) with a zoom per event."""
    first = analyses[0]
    events = _events(first, warmup)
    fig = Figure(figsize=(12, 10.5 if events else 8))
    names = [_title(a) for a in analyses]
    (ax_i, ax_e, ax_p), zooms = _grids(fig, 3, right_in=_legend_in([f"i_inv {n}" for n in names]
                                                                   + [f"i_ref ({first.label})"]),
                                       top_in=0.85, zoom=len(events), zoom_share=1.0 / 4.0)
    run0 = first.run
    shown0 = _shown(first, warmup)
    ax_i.plot(run0.t[shown0], run0.i_ref[shown0], color="k", linewidth=0.8, linestyle="--",
              label=f"i_ref ({first.label})")
    t_min, t_max = np.inf, -np.inf
    for analysis in analyses:
        run, name = analysis.run, _title(analysis)
        shown = _shown(analysis, warmup)
        t = run.t[shown]
        t_min, t_max = min(t_min, float(t[0])), max(t_max, float(t[-1] + run.ts))
        ax_i.plot(t, run.i_inv[shown], linewidth=0.8, label=f"i_inv {name}")
        ax_e.plot(t, run.i_ref[shown] - run.i_inv[shown], linewidth=0.8, label=name)
        segments = [s for s in analysis.segments if warmup or not s.plan.warmup]
        t_cyc = np.concatenate([s.power.t_start for s in segments]) if segments else np.zeros(0)
        p_cyc = np.concatenate([s.power.p_w for s in segments]) if segments else np.zeros(0)
        ax_p.step(t_cyc, p_cyc / 1e3, where="post", label=name)
    ax_i.set_ylabel("current (A)")
    ax_i.set_title((title or "comparison") + ": " + " vs ".join(_title(a) for a in analyses), pad=28, y=1.0)
    ax_e.set_ylabel("error i_ref - i_inv (A)")
    ax_p.set_ylabel("P per cycle (kW)")
    ax_p.set_xlabel("time t (s)")
    for ax, label in ((ax_i, True), (ax_e, False), (ax_p, False)):
        _mark(ax, events, [trip.t for a in analyses for trip in a.trips], label)
        ax.grid(True, alpha=0.3)
        ax.legend(**_LEGEND)
        ax.set_xlim(t_min, t_max)
    _zoom_row(zooms, analyses, events, reference=True)
    return fig


def overlay_figure(analyses: list[RunAnalysis], path: Path, *, title: str | None = None,
                   warmup: bool = False) -> Path:
    """Write :func:`overlay_plot` to ``path`` (PNG); return the path."""
    return _save(overlay_plot(analyses, title=title, warmup=warmup), path)


def verdict_figure(entries: list[dict[str, Any]], metrics: dict[str, str], path: Path, *,
                   title: str | None = None) -> Path:
    """Bar chart of a scenario's verdict entries: one panel per metric, a group of bars per segment.

    Parameters
    ----------
    entries : list of dict
        The scenario's entries of :attr:`gfvsi_tools.analysis.verdict.Comparison.verdict`.
    metrics : dict of str to str
        Metric -> meaning (panel order).
    path : Path
        PNG to write.
    title : str, optional
        Figure title (the scenario).
    """
    units = {"tracking_rms_pct": "RMS error (% rated)", "tracking_peak_a": "peak error (A)",
             "settling_5pct_ms": "5 % settling (ms)", "thd_pct": "THD (%)", "tdd_pct": "TDD (%)"}
    segments = list(dict.fromkeys(e["segment"]["event"] for e in entries))
    controllers = list(dict.fromkeys(name for e in entries for name in e["values"]))
    fig = Figure(figsize=(12, 2.3 * len(metrics) + 1.0))
    axes, _ = _grids(fig, len(metrics), right_in=_legend_in([*controllers, "physical limit"]), top_in=0.45,
                     bottom_in=1.3)
    width = 0.8 / max(len(controllers), 1)
    x = np.arange(len(segments))
    for ax, metric in zip(axes, metrics, strict=True):
        rows = {e["segment"]["event"]: e for e in entries if e["metric"] == metric}
        for j, name in enumerate(controllers):
            values = [rows[s]["values"].get(name) if s in rows else None for s in segments]
            heights = [np.nan if v is None else v for v in values]
            ax.bar(x + (j - (len(controllers) - 1) / 2) * width, heights, width, label=name)
        limits = [rows[s]["limit"] if s in rows else None for s in segments]
        if any(v is not None for v in limits):
            ax.scatter(x[[v is not None for v in limits]], [v for v in limits if v is not None], marker="_",
                       s=600, color="k", zorder=3, label="physical limit")
        ax.set_ylabel(units.get(metric, metric))
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(**_LEGEND)
    axes[-1].set_xticks(x, segments, rotation=15, ha="right")
    axes[-1].set_xlabel("segment (what started it)")
    fig.suptitle(f"{title or 'comparison'}: verdict per segment (less is better; no bar: no value)")
    return _save(fig, path, xlabel_in=0.8)  # below the slanted segment names
