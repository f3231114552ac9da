"""The simulator's figures: boxplots, position heatmaps, curvature histograms, resets vs CR.

They mirror the supplementary figures of the ARC paper (boxplots of each
metric by controller, physical-position heat maps with obstacles in black and
a log colour scale, histograms of the average curvature per path, and resets
against the complexity ratio), so a reproduction can be compared with the
paper figure by figure.

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg
canvas directly, never through ``pyplot``: no global figure registry, no
backend selection that could open a window or clash with a caller's, and
nothing left allocated after a call. Every PNG carries the run's provenance
(seed, parameters, version) as PNG text chunks, so an image that travels alone
still says how to regenerate it.

Two choices keep them cheap, since every ``arc-rdw simulate`` draws three:
matplotlib is imported on the first figure drawn, not with this module (whose
labels and colours the report and the tables use without drawing anything),
and every figure has a fixed layout, its margins given in inches sized for the
labels it carries. Matplotlib's constrained layout measured every tick label
of every axes in an extra draw before the real one; without it a figure
is drawn and saved 1.6 to 2 times faster (bench/README.md, "Figures").
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from arc_rdw.sim.metrics import METRICS
from arc_rdw.sim.runner import HEATMAP_CELL

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.path import Path as MplPath
    from shapely.geometry import Polygon

    from arc_rdw.core.layouts import Environment
    from arc_rdw.sim.runner import Heatmap

__all__ = [
    "CONTROLLER_COLOURS",
    "CrPoint",
    "boxplots",
    "curvature_histogram",
    "environment_boxplots",
    "heatmaps",
    "resets_vs_cr",
]

#: One colour per controller in every figure, so panels can be read together.
CONTROLLER_COLOURS: Mapping[str, str] = {
    "arc": "#1b9e77",
    "apf": "#d95f02",
    "s2c": "#7570b3",
    "none": "#666666",
}
#: Metric labels on axes; units come from :data:`~arc_rdw.sim.metrics.METRICS`.
METRIC_LABELS: Mapping[str, str] = {
    "resets": "Number of resets",
    "distance_between_resets": "Distance walked between resets",
    "average_alignment": "Average alignment score",
    "average_curvature": "Average curvature rate",
    "physical_distance": "Physical distance walked",
    "virtual_distance": "Virtual distance walked",
}
_DPI = 120


@dataclass(frozen=True, slots=True)
class CrPoint:
    """One environment in the resets-against-CR plot."""

    label: str
    #: The complexity ratio the paper reports, or None for a layout it did not use.
    paper_ratio: float | None
    #: The ratio :func:`~arc_rdw.core.complexity.complexity_report` computes.
    ratio: float
    #: Mean resets per path, per controller.
    mean_resets: Mapping[str, float]


def _colour(controller: str) -> str:
    return CONTROLLER_COLOURS.get(controller, "#444444")


def _label(metric: str) -> str:
    return f"{METRIC_LABELS.get(metric, metric)} ({METRICS.get(metric, '')})"


def _finite(values: Sequence[float] | np.ndarray) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    return arr[np.isfinite(arr)]


def _figure(width: float, height: float) -> Figure:
    """An empty figure of ``width`` x ``height`` inches on its own Agg canvas,
    with no layout engine: each figure places its axes itself."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    fig.set_layout_engine("none")  # even if a matplotlibrc asks for one
    FigureCanvasAgg(fig)
    return fig


@dataclass(frozen=True, slots=True)
class _Margins:
    """Room around a figure's axes and between them, in inches.

    In inches rather than matplotlib's fractions of the figure, so that the
    room for tick labels, axis labels and titles stays the same whatever the
    figure's size. Each figure's margins fit the text it carries at the
    default font sizes: y tick labels of up to six characters, one title
    line per axes, a suptitle.
    """

    left: float
    right: float
    bottom: float
    top: float
    #: Between neighbouring columns (the next axes' y tick labels and label).
    wgap: float = 0.0
    #: Between neighbouring rows (x tick labels above, the next axes' title).
    hgap: float = 0.0


#: A boxplot grid: y labels left of each column, a title above each axes.
_BOXPLOT_MARGINS = _Margins(left=0.8, right=0.15, bottom=0.35, top=0.6, wgap=0.85, hgap=0.65)
#: The heat maps: y labels left of each panel; ``right`` holds the colour bar.
_HEATMAP_MARGINS = _Margins(left=0.55, right=1.1, bottom=0.5, top=0.65, wgap=0.4)
_COLOUR_BAR_GAP = 0.2
_COLOUR_BAR_WIDTH = 0.15


def _grid(
    fig: Figure, rows: int, cols: int, margins: _Margins, *, sharey: bool = False
) -> np.ndarray:
    """``rows`` x ``cols`` axes placed by ``margins``."""
    width, height = (float(v) for v in fig.get_size_inches())
    cell_w = (width - margins.left - margins.right - (cols - 1) * margins.wgap) / cols
    cell_h = (height - margins.bottom - margins.top - (rows - 1) * margins.hgap) / rows
    return fig.subplots(
        rows,
        cols,
        squeeze=False,
        sharey=sharey,
        gridspec_kw={
            "left": margins.left / width,
            "right": 1.0 - margins.right / width,
            "bottom": margins.bottom / height,
            "top": 1.0 - margins.top / height,
            "wspace": margins.wgap / cell_w,
            "hspace": margins.hgap / cell_h,
        },
    )


def _title(ax: Axes, text: str, *, fontsize: float | None = None) -> None:
    """``text`` above ``ax`` at a fixed height.

    Matplotlib places a title itself unless given its height, and to do so
    measures the axes' y tick labels once more for every title drawn, to dodge
    the scale factor (``1e4``) it may print above the axis's top left corner.
    These titles are centred and narrower than their axes (but the
    histogram's, whose counts of paths never take a scale factor), so they
    cannot meet it, and the measuring is left out.
    """
    # fontsize=None would mean the body text's size, not the title's.
    ax.set_title(text, fontdict=None if fontsize is None else {"fontsize": fontsize}, y=1.0)


def _save(fig: Figure, path: Path, title: str, provenance: Mapping[str, Any]) -> Path:
    """Write ``fig`` as PNG with the provenance in its text chunks."""
    version = str(provenance.get("arc_rdw_version", ""))
    metadata = {
        "Title": title,
        "Software": f"arc-rdw {version}".strip(),
        "Description": json.dumps(provenance, sort_keys=True, separators=(",", ":")),
    }
    fig.savefig(path, format="png", dpi=_DPI, metadata=metadata)
    return path


def _boxplot_axes(ax: Axes, data: Mapping[str, np.ndarray], metric: str) -> None:
    names = list(data)
    series = [_finite(data[c]) for c in names]
    # An empty series would make matplotlib drop the box and misalign labels.
    series = [s if s.size else np.array([math.nan]) for s in series]
    boxes = ax.boxplot(
        series,
        tick_labels=[c.upper() for c in names],
        patch_artist=True,
        medianprops={"color": "black"},
    )
    for patch, name in zip(boxes["boxes"], names, strict=True):
        patch.set_facecolor(_colour(name))
        patch.set_alpha(0.6)
    ax.set_ylabel(METRICS.get(metric, ""), fontsize=8)
    ax.grid(axis="y", alpha=0.3)


def boxplots(
    by_metric: Mapping[str, Mapping[str, np.ndarray]],
    path: Path,
    *,
    title: str,
    provenance: Mapping[str, Any],
) -> Path:
    """One boxplot per metric, one box per controller (median, IQR, 1.5 IQR whiskers).

    The whiskers use the same 1.5 IQR fences as the outlier replacement of
    the statistics, so the points drawn beyond them are exactly the values
    the analysis replaced by the median.
    """
    metrics = list(by_metric)
    cols = min(3, len(metrics))
    rows = math.ceil(len(metrics) / cols)
    fig = _figure(4.2 * cols, 3.4 * rows)
    axes = _grid(fig, rows, cols, _BOXPLOT_MARGINS).ravel()
    for ax, metric in zip(axes, metrics, strict=False):
        _boxplot_axes(ax, by_metric[metric], metric)
        _title(ax, METRIC_LABELS.get(metric, metric), fontsize=9)
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    fig.suptitle(title)
    return _save(fig, path, title, provenance)


def environment_boxplots(
    by_environment: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
    path: Path,
    *,
    title: str,
    provenance: Mapping[str, Any],
) -> Path:
    """The paper's combined figure: one row per environment, one column per metric."""
    envs = list(by_environment)
    metrics = list(next(iter(by_environment.values()))) if envs else []
    rows, cols = max(1, len(envs)), max(1, len(metrics))
    fig = _figure(4.0 * cols, 3.2 * rows)
    axes = _grid(fig, rows, cols, _BOXPLOT_MARGINS)
    for r, env in enumerate(envs):
        for c, metric in enumerate(metrics):
            ax = axes[r, c]
            _boxplot_axes(ax, by_environment[env][metric], metric)
            _title(ax, f"{env}: {METRIC_LABELS.get(metric, metric)}", fontsize=9)
    fig.suptitle(title)
    return _save(fig, path, title, provenance)


def _polygon_path(poly: Polygon) -> MplPath:
    """A matplotlib path of a polygon with its holes (even-odd fill leaves them open)."""
    from matplotlib.path import Path as MplPath

    vertices: list[tuple[float, float]] = []
    codes: list[np.uint8] = []
    for ring in (poly.exterior, *poly.interiors):
        coords = [(float(x), float(y)) for x, y in ring.coords]
        vertices.extend(coords)
        codes.extend([MplPath.MOVETO, *([MplPath.LINETO] * (len(coords) - 2)), MplPath.CLOSEPOLY])
    return MplPath(vertices, codes)


def _heatmap_axes(fig: Figure, panels: int, aspect: float) -> tuple[list[Axes], Axes]:
    """``panels`` axes side by side, each as tall as ``aspect`` times its width
    (the environment's, drawn at equal scale), and the colour bar's axes right
    of them, 85 % of their height; the block is centred in the figure."""
    width, height = (float(v) for v in fig.get_size_inches())
    m = _HEATMAP_MARGINS
    room_w = (width - m.left - m.right - (panels - 1) * m.wgap) / panels
    room_h = height - m.bottom - m.top
    panel_w = min(room_w, room_h / aspect)
    panel_h = panel_w * aspect
    x = (width - (m.left + panels * panel_w + (panels - 1) * m.wgap + m.right)) / 2 + m.left
    y = m.bottom + (room_h - panel_h) / 2
    axes = []
    for _ in range(panels):
        axes.append(fig.add_axes((x / width, y / height, panel_w / width, panel_h / height)))
        x += panel_w + m.wgap
    bar_h = 0.85 * panel_h
    bar = fig.add_axes(
        (
            (x - m.wgap + _COLOUR_BAR_GAP) / width,
            (y + (panel_h - bar_h) / 2) / height,
            _COLOUR_BAR_WIDTH / width,
            bar_h / height,
        )
    )
    return axes, bar


def heatmaps(
    maps: Mapping[str, Heatmap],
    environment: Environment,
    path: Path,
    *,
    title: str,
    provenance: Mapping[str, Any],
) -> Path:
    """Frames spent per physical cell, one panel per controller, on one log colour scale.

    The colour scale is shared so that panels compare directly (the paper's
    combined heat maps); it is logarithmic because the users of S2C and APF
    spend orders of magnitude more time near the centre than at the walls.
    Cells never visited are left white, obstacles are black and the boundary
    is outlined in black.
    """
    from matplotlib.colors import LogNorm
    from matplotlib.patches import PathPatch

    names = list(maps)
    peak = max((int(m.counts.max()) for m in maps.values()), default=1)
    norm = LogNorm(vmin=1.0, vmax=max(2.0, float(peak)))
    minx, miny, maxx, maxy = environment.bounds
    panels = max(1, len(names))
    aspect = (maxy - miny) / max(maxx - minx, 1e-9)
    fig = _figure(3.6 * panels + 1.0, 3.6 * aspect + 0.9)
    axes, bar_axes = _heatmap_axes(fig, panels, aspect)
    mesh = None
    for ax, name in zip(axes, names, strict=False):
        heat = maps[name]
        counts = np.ma.masked_less(heat.counts.astype(np.float64), 1.0)
        mesh = ax.pcolormesh(heat.x_edges, heat.y_edges, counts, cmap="viridis", norm=norm)
        for obstacle in environment.obstacles:
            ax.add_patch(PathPatch(_polygon_path(obstacle), facecolor="black", edgecolor="black"))
        bx, by = environment.boundary.exterior.xy
        ax.plot(bx, by, color="black", linewidth=1.5)
        ax.set_aspect("equal")
        ax.set_xlim(minx, maxx)
        ax.set_ylim(miny, maxy)
        _title(ax, name.upper())
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    if mesh is not None:
        bar = fig.colorbar(mesh, cax=bar_axes)
        bar.set_label(f"frames per {HEATMAP_CELL:g} m cell (log scale)")
    else:  # no controller, no colours
        bar_axes.remove()
    fig.suptitle(title)
    return _save(fig, path, title, provenance)


def curvature_histogram(
    by_controller: Mapping[str, np.ndarray],
    path: Path,
    *,
    title: str,
    provenance: Mapping[str, Any],
) -> Path:
    """Histogram of the average curvature rate per path, by controller, on shared bins.

    Bins are 0.25 deg/s wide from 0 to the largest value, so a controller that
    always applies the same rate (APF) shows as one tall bar, as in the paper.
    """
    values = {c: _finite(v) for c, v in by_controller.items()}
    top = max((float(v.max()) for v in values.values() if v.size), default=1.0)
    edges = [float(e) for e in np.arange(0.0, math.floor(top / 0.25) * 0.25 + 0.5, 0.25)]
    fig = _figure(7.0, 4.0)
    ax = _grid(fig, 1, 1, _Margins(left=0.65, right=0.15, bottom=0.5, top=0.35))[0, 0]
    for name, v in values.items():
        colour = _colour(name)
        ax.hist(v, bins=edges, alpha=0.45, color=colour, label=name.upper())
        ax.hist(v, bins=edges, histtype="step", color=colour, linewidth=1.2)
    ax.set_xlabel(_label("average_curvature"))
    ax.set_ylabel("paths")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    _title(ax, title)
    return _save(fig, path, title, provenance)


def resets_vs_cr(
    points: Sequence[CrPoint],
    path: Path,
    *,
    title: str,
    provenance: Mapping[str, Any],
) -> Path:
    """Mean resets per path against the complexity ratio, per controller.

    Two panels: against the ratios the paper printed (its figure) and against
    the ratios our implementation of its stated definition gives, since the
    two disagree for environments B and C (see :mod:`arc_rdw.core.complexity`).
    The resets axis is logarithmic above 1 reset (linear below, so that a
    tiny run with no reset still plots): S2C in environment C resets two
    orders of magnitude more often than ARC in A.
    """
    controllers = list(dict.fromkeys(c for p in points for c in p.mean_resets))
    fig = _figure(10.0, 4.2)
    margins = _Margins(left=0.75, right=0.45, bottom=0.5, top=0.45, wgap=0.45)
    axes = _grid(fig, 1, 2, margins, sharey=True)[0]
    panels = (
        (axes[0], "CR reported by the paper", [p.paper_ratio for p in points]),
        (axes[1], "CR computed by arc-rdw (paper's definition)", [p.ratio for p in points]),
    )
    for ax, xlabel, xs in panels:
        for name in controllers:
            pairs = sorted(
                (float(x), p.mean_resets[name])
                for x, p in zip(xs, points, strict=True)
                if x is not None and math.isfinite(x) and name in p.mean_resets
            )
            if pairs:
                ax.plot(
                    [a for a, _ in pairs],
                    [b for _, b in pairs],
                    marker="o",
                    color=_colour(name),
                    label=name.upper(),
                )
        for x, p in zip(xs, points, strict=True):
            if x is not None and math.isfinite(x) and p.mean_resets:
                ax.annotate(
                    f"{p.label} ({x:.3f})",
                    (float(x), max(p.mean_resets.values())),
                    textcoords="offset points",
                    xytext=(4, 6),
                    fontsize=8,
                )
        ax.set_xlabel(xlabel)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("mean resets per path")
    axes[0].legend()
    fig.suptitle(title)
    return _save(fig, path, title, provenance)
