"""Running experiments: paths x controllers, spread over processes.

Work is cut into tasks of :data:`CHUNK` consecutive path indices per
controller, whatever the number of workers, and every path draws from its own
seeded generator, so the same seed gives byte-identical per-path metrics with
one worker or many. Each task rebuilds its layout and paths from small
picklable inputs instead of shipping arrays between processes.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from importlib.metadata import version
from typing import Any

import numpy as np
from shapely.geometry import Point

from arc_rdw.core.controllers import CONTROLLERS, ControllerParams, check_reading, controller_params
from arc_rdw.core.engine import EngineParams, Frame
from arc_rdw.core.geometry import FloatArray, IntArray
from arc_rdw.core.layouts import BUILTIN_LAYOUTS, Layout, builtin_layout, prepare
from arc_rdw.core.resets import create_resetter, split_pair
from arc_rdw.protocol.errors import ControllerError
from arc_rdw.protocol.layout import LayoutDocument
from arc_rdw.sim.kernels import heatmap_kernel
from arc_rdw.sim.metrics import PathMetrics, path_metrics
from arc_rdw.sim.paths import WalkerParams, make_paths
from arc_rdw.sim.walker import simulate_paths

__all__ = ["CHUNK", "ExperimentResult", "Heatmap", "Trace", "run_experiment", "run_experiments"]

#: Paths per task. Fixed, so results never depend on how many workers run.
CHUNK = 50
#: Heatmap cell size, metres.
HEATMAP_CELL = 0.25
#: Trace columns, in order.
TRACE_COLUMNS = (
    "path",
    "frame",
    "phys_x",
    "phys_y",
    "phys_heading",
    "virt_x",
    "virt_y",
    "virt_heading",
    "translation",
    "curvature",
    "rotation",
    "alignment",
    "reset",
)


@dataclass(frozen=True, slots=True)
class Heatmap:
    """Frames spent in each physical cell: ``counts[iy, ix]`` over ``x_edges``/``y_edges``."""

    counts: IntArray
    x_edges: FloatArray
    y_edges: FloatArray

    def __add__(self, other: Heatmap) -> Heatmap:
        return Heatmap(self.counts + other.counts, self.x_edges, self.y_edges)


@dataclass(frozen=True, slots=True)
class Trace:
    """Per-frame rows of one controller's paths, columns as :data:`TRACE_COLUMNS`."""

    columns: dict[str, np.ndarray]


@dataclass(slots=True)
class ExperimentResult:
    """Everything one ``simulate`` run produced, for writing and reporting."""

    layout: str
    controllers: list[str]
    metrics: list[PathMetrics]
    heatmaps: dict[str, Heatmap]
    traces: dict[str, Trace]
    params: dict[str, Any]
    elapsed_s: float = 0.0
    frames: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def by_controller(self, metric: str) -> dict[str, np.ndarray]:
        """``{controller: values in path order}`` for one metric."""
        out: dict[str, list[float]] = {c: [] for c in self.controllers}
        for row in sorted(self.metrics, key=lambda m: m.path):
            out[row.controller].append(float(getattr(row, metric)))
        return {c: np.asarray(v) for c, v in out.items()}


@dataclass(frozen=True, slots=True)
class _Task:
    layout: str  # a built-in name, or a document's JSON
    controller: str  # a label: "apf", or "apf+arc" with a resetter
    params: ControllerParams  # built and checked once, in run_experiments
    reading: str
    indices: tuple[int, ...]
    waypoints: int
    seed: int
    walker: WalkerParams
    trace: bool


@dataclass(frozen=True, slots=True)
class _TaskResult:
    controller: str
    metrics: list[PathMetrics]
    heatmap: Heatmap
    trace: Trace | None
    frames: int


def _load(ref: str) -> Layout:
    if ref in BUILTIN_LAYOUTS:
        return builtin_layout(ref)
    return prepare(LayoutDocument.model_validate_json(ref))


def _heatmap_edges(layout: Layout) -> tuple[FloatArray, FloatArray]:
    minx, miny, maxx, maxy = layout.physical.bounds
    nx = max(1, math.ceil((maxx - minx) / HEATMAP_CELL))
    ny = max(1, math.ceil((maxy - miny) / HEATMAP_CELL))
    return (
        minx + HEATMAP_CELL * np.arange(nx + 1, dtype=np.float64),
        miny + HEATMAP_CELL * np.arange(ny + 1, dtype=np.float64),
    )


def _run_task(task: _Task) -> _TaskResult:
    layout = _load(task.layout)
    paths = make_paths(
        layout,
        seed=task.seed,
        indices=list(task.indices),
        n_waypoints=task.waypoints,
        params=task.walker,
    )
    x_edges, y_edges = _heatmap_edges(layout)
    nx, ny = len(x_edges) - 1, len(y_edges) - 1
    counts = np.zeros((ny, nx), dtype=np.int64)
    flat = counts.reshape(-1)
    x0, y0 = float(x_edges[0]), float(y_edges[0])
    heatmap = heatmap_kernel()
    chunks: list[list[np.ndarray]] = [[] for _ in TRACE_COLUMNS]
    #: Frames traced so far of each path, by path index.
    frame_no = np.zeros(max(task.indices) + 1, dtype=np.int64)

    def sink(
        slot_path: IntArray, active: np.ndarray, fr: Frame, pos: FloatArray, heading: FloatArray
    ) -> None:
        heatmap(pos, active, x0, y0, HEATMAP_CELL, nx, ny, flat)
        if task.trace:
            rows = np.flatnonzero(active)
            idx = slot_path[rows]
            numbers = frame_no[idx]
            frame_no[idx] += 1  # a path walks in one slot: no index repeats
            values: tuple[np.ndarray, ...] = (
                idx,
                numbers,
                pos[rows, 0],
                pos[rows, 1],
                heading[rows],
                fr.virt_pos[rows, 0],
                fr.virt_pos[rows, 1],
                fr.virt_heading[rows],
                fr.translation[rows],
                fr.curvature[rows],
                fr.rotation[rows],
                fr.alignment[rows],
                fr.reset[rows],
            )
            for store, value in zip(chunks, values, strict=True):
                store.append(value)

    name, resetter = split_pair(task.controller)
    results = simulate_paths(
        layout,
        name,
        paths,
        controller_params=task.params,
        reading=task.reading,
        resetter=resetter,
        walker=task.walker,
        batch=len(paths),
        sink=sink,
    )
    starts = {p.index: (float(p.phys_start[0]), float(p.phys_start[1])) for p in paths}
    metrics = [
        path_metrics(layout.name, task.controller, r, starts[r.index], task.walker.dt)
        for r in results
    ]
    trace = None
    if task.trace:
        trace = Trace(
            {name: np.concatenate(c) for name, c in zip(TRACE_COLUMNS, chunks, strict=True)}
        )
    return _TaskResult(
        controller=task.controller,
        metrics=metrics,
        heatmap=Heatmap(counts, x_edges, y_edges),
        trace=trace,
        frames=sum(r.frames for r in results),
    )


#: Relative cost of a controller's paths, for scheduling only: reset-heavy
#: controllers take many more frames per path (S2C in the paper's C: ~20x ARC).
_CONTROLLER_COST = {"s2c": 20.0, "apf": 2.0}


def run_experiment(
    layout: Layout,
    controllers: Sequence[str],
    *,
    paths: int,
    waypoints: int,
    seed: int,
    workers: int = 1,
    trace: bool = False,
    params: Mapping[str, Mapping[str, object]] | None = None,
    walker: WalkerParams | None = None,
    progress: Callable[[int, int], None] | None = None,
    reading: str = "paper",
) -> ExperimentResult:
    """Walk ``paths`` random paths of ``waypoints`` waypoints with each controller.

    ``controllers`` are names or ``controller+resetter`` pairs (``"apf+arc"``);
    ``params`` maps one of them to parameter overrides; ``reading`` selects
    every rule and constant not overridden; ``progress`` is called with
    (tasks done, tasks total) as tasks finish.
    """
    [result] = run_experiments(
        [layout],
        controllers,
        paths=paths,
        waypoints=waypoints,
        seed=seed,
        workers=workers,
        trace=trace,
        params=params,
        walker=walker,
        progress=progress,
        reading=reading,
    )
    return result


def run_experiments(
    layouts: Sequence[Layout],
    controllers: Sequence[str],
    *,
    paths: int,
    waypoints: int,
    seed: int,
    workers: int = 1,
    trace: bool = False,
    params: Mapping[str, Mapping[str, object]] | None = None,
    walker: WalkerParams | None = None,
    progress: Callable[[int, int], None] | None = None,
    reading: str = "paper",
) -> list[ExperimentResult]:
    """:func:`run_experiment` for several layouts sharing one pool of workers.

    Tasks are started most expensive first (reset-heavy controllers, layouts
    with more obstacles), so the long ones do not run alone at the end; each
    result's ``elapsed_s`` is its tasks' run time divided by the workers. The
    order of execution never changes a result: tasks are reassembled in a
    fixed order.
    """
    wp = walker or WalkerParams()
    params = params or {}
    check_reading(reading)
    built = {
        c: controller_params(split_pair(c)[0], params.get(c), reading=reading) for c in controllers
    }
    for key in params:
        if key not in built:
            raise ControllerError(
                f"parameters given for {key!r}, which is not among the controllers run",
                field="controller.name",
            )
    tasks: list[tuple[int, _Task]] = []
    for k, layout in enumerate(layouts):
        ref = layout.name if layout.name in BUILTIN_LAYOUTS else layout.document.model_dump_json()
        for c in controllers:
            for lo in range(0, paths, CHUNK):
                indices = tuple(range(lo, min(lo + CHUNK, paths)))
                tasks.append(
                    (k, _Task(ref, c, built[c], reading, indices, waypoints, seed, wp, trace))
                )

    def cost(item: tuple[int, _Task]) -> float:
        k, task = item
        env = layouts[k].physical
        name = split_pair(task.controller)[0]
        weight = _CONTROLLER_COST.get(name, 1.0) * (1 + len(env.obstacles))
        # Steering to a centre inside an obstacle resets all the time (S2C in C).
        if name == "s2c" and not env.free.contains(Point(env.centre)):
            weight *= 5.0
        return weight * len(task.indices)

    order = sorted(range(len(tasks)), key=lambda i: -cost(tasks[i]))
    done: dict[int, tuple[_TaskResult, float]] = {}
    if workers <= 1 or len(tasks) == 1:
        for n, i in enumerate(order):
            t0 = time.perf_counter()
            done[i] = (_run_task(tasks[i][1]), time.perf_counter() - t0)
            if progress:
                progress(n + 1, len(tasks))
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures: dict[Future[tuple[_TaskResult, float]], int] = {
                pool.submit(_timed_task, tasks[i][1]): i for i in order
            }
            for n, fut in enumerate(as_completed(futures)):
                done[futures[fut]] = fut.result()
                if progress:
                    progress(n + 1, len(tasks))
    share = max(1, min(workers, len(tasks)))
    results = []
    for k, layout in enumerate(layouts):
        mine = [done[i] for i in range(len(tasks)) if tasks[i][0] == k]
        results.append(
            _assemble(
                layout,
                controllers,
                [r for r, _ in mine],
                _provenance(layout, controllers, built, reading),
                paths,
                waypoints,
                seed,
                wp,
                elapsed_s=sum(t for _, t in mine) / share,
            )
        )
    return results


def _timed_task(task: _Task) -> tuple[_TaskResult, float]:
    t0 = time.perf_counter()
    return _run_task(task), time.perf_counter() - t0


def _provenance(
    layout: Layout, controllers: Sequence[str], built: Mapping[str, ControllerParams], reading: str
) -> dict[str, Any]:
    """What ran, beyond the controllers' parameters: the reading, each
    controller's resetter and its parameters, the engine's trigger rules."""
    resetters = {}
    for c in controllers:
        name, resetter = split_pair(c)
        chosen = create_resetter(
            resetter or CONTROLLERS[name][0].default_resetter, layout, reading=reading
        )
        resetters[c] = {"name": chosen.name, "params": chosen.params.as_dict()}
    engine = EngineParams.of_reading(reading)
    return {
        "reading": reading,
        "controllers": {c: p.as_dict() for c, p in built.items()},
        "resetters": resetters,
        "engine": engine.as_dict(),
    }


def _assemble(
    layout: Layout,
    controllers: Sequence[str],
    done: list[_TaskResult],
    setup: dict[str, Any],
    paths: int,
    waypoints: int,
    seed: int,
    wp: WalkerParams,
    *,
    elapsed_s: float,
) -> ExperimentResult:
    """One layout's result from its tasks' results, in task order."""
    metrics = sorted(
        (m for r in done for m in r.metrics),
        key=lambda m: (list(controllers).index(m.controller), m.path),
    )
    heatmaps: dict[str, Heatmap] = {}
    traces: dict[str, list[Trace]] = {}
    for r in done:
        heatmaps[r.controller] = (
            heatmaps[r.controller] + r.heatmap if r.controller in heatmaps else r.heatmap
        )
        if r.trace is not None:
            traces.setdefault(r.controller, []).append(r.trace)
    merged = {
        c: Trace({k: np.concatenate([t.columns[k] for t in ts]) for k in TRACE_COLUMNS})
        for c, ts in traces.items()
    }
    return ExperimentResult(
        layout=layout.name,
        controllers=list(controllers),
        metrics=metrics,
        heatmaps=heatmaps,
        traces=merged,
        params={
            "layout": layout.name,
            "layout_digest": layout.digest,
            **setup,
            "paths": paths,
            "waypoints": waypoints,
            "seed": seed,
            "walker": asdict(wp),
            "chunk": CHUNK,
            "arc_rdw_version": version("arc-rdw"),
        },
        elapsed_s=elapsed_s,
        frames=sum(r.frames for r in done),
    )
