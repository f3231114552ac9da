"""One simulation directory: writing it and reading it back.

:func:`write_outputs` turns one :class:`~arc_rdw.sim.runner.ExperimentResult`
into files: ``metrics.csv`` / ``metrics.parquet`` (one row per path and
controller), optional ``trace-<controller>.parquet``, ``summary.json``
(descriptive statistics, timing), ``run.json`` (provenance) and PNG figures;
:func:`load_run` reads one back for the report.

Provenance: ``metrics.csv`` stays a plain CSV that any reader loads; its
seed, reading, parameters and version are in the sidecar ``run.json`` next to
it, which also holds the exact command that regenerates the directory.
Parquet files carry the same record in their schema metadata (key
``arc_rdw``), PNGs in their text chunks, and ``summary.json`` under ``params``.

pyarrow (and, through :mod:`arc_rdw.sim.plots`, matplotlib) is imported when
a file needs it, not with this module: reading a run back for the report
needs neither.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from arc_rdw.core.complexity import complexity_report
from arc_rdw.core.layouts import Layout
from arc_rdw.sim import plots
from arc_rdw.sim.metrics import METRICS, PathMetrics
from arc_rdw.sim.runner import ExperimentResult

__all__ = [
    "FILES",
    "RunData",
    "by_metric",
    "describe",
    "load_run",
    "read_metrics_csv",
    "write_json",
    "write_outputs",
]

#: Output file names of one simulation directory.
FILES: Mapping[str, str] = {
    "csv": "metrics.csv",
    "parquet": "metrics.parquet",
    "run": "run.json",
    "summary": "summary.json",
    "boxplots": "boxplots.png",
    "heatmaps": "heatmaps.png",
    "curvature": "curvature-histogram.png",
}
#: Key of the provenance record in Parquet schema metadata.
PARQUET_METADATA_KEY = b"arc_rdw"
_SUMMARY_STATS = ("mean", "median", "q1", "q3", "iqr", "min", "max", "n")


def describe(values: Iterable[float]) -> dict[str, float | int | None]:
    """Mean, median, quartiles, IQR, min, max and count of the finite values.

    Quartiles use numpy's default linear interpolation (R's ``type = 7``), the
    same as the outlier rule of :func:`arc_rdw.sim.stats.replace_outliers`, so the
    IQR printed is the one the analysis used. Non-finite values (a path with
    no frame outside a reset has no average alignment) are left out and
    ``n`` says how many remained; with none left every statistic is None.
    """
    arr = np.asarray(list(values), dtype=np.float64)
    arr = arr[np.isfinite(arr)]
    if arr.size == 0:
        return {name: (0 if name == "n" else None) for name in _SUMMARY_STATS}
    q1, median, q3 = (float(q) for q in np.quantile(arr, [0.25, 0.5, 0.75]))
    return {
        "mean": float(arr.mean()),
        "median": median,
        "q1": q1,
        "q3": q3,
        "iqr": q3 - q1,
        "min": float(arr.min()),
        "max": float(arr.max()),
        "n": int(arr.size),
    }


def _csv_cell(value: object) -> str:
    """One CSV cell, written so that it parses back to the identical value.

    Floats use ``repr`` (the shortest string that round-trips), NaN is
    ``NaN`` and booleans ``true``/``false``, which pandas, R and spreadsheets
    all read; the output depends on nothing but the values, so equal runs give
    byte-identical files.
    """
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        number = float(value)  # numpy 2 reprs its scalars as "np.float64(...)"
        return "NaN" if math.isnan(number) else repr(number)
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


_FIELD_TYPES = {f.name: str(f.type) for f in fields(PathMetrics)}


def _parse_cell(kind: str, text: str) -> Any:
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    if kind == "bool":
        return text == "true"
    return text


def read_metrics_csv(path: Path) -> list[PathMetrics]:
    """The rows of a ``metrics.csv`` written by :func:`write_outputs`."""
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        return [
            PathMetrics(**{k: _parse_cell(_FIELD_TYPES[k], v) for k, v in row.items()})
            for row in reader
        ]


def _write_csv(rows: Sequence[PathMetrics], path: Path) -> None:
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(PathMetrics.columns())
        for row in rows:
            writer.writerow([_csv_cell(getattr(row, c)) for c in PathMetrics.columns()])


def _parquet_metadata(provenance: Mapping[str, Any]) -> dict[bytes, bytes]:
    return {PARQUET_METADATA_KEY: json.dumps(provenance, sort_keys=True).encode()}


def _write_metrics_parquet(
    rows: Sequence[PathMetrics], path: Path, provenance: Mapping[str, Any]
) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrow_types = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_()}
    schema = pa.schema(
        [pa.field(c, arrow_types[_FIELD_TYPES[c]]) for c in PathMetrics.columns()],
        metadata=_parquet_metadata(provenance),
    )
    table = pa.table({c: [getattr(r, c) for r in rows] for c in PathMetrics.columns()}, schema)
    pq.write_table(table, path)


def _write_trace_parquet(
    columns: Mapping[str, np.ndarray], path: Path, provenance: Mapping[str, Any]
) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({name: pa.array(values) for name, values in columns.items()})
    pq.write_table(table.replace_schema_metadata(_parquet_metadata(provenance)), path)


def _json_ready(value: Any) -> Any:
    """``value`` with NaN/inf turned into None: strict JSON has no NaN."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    return value


def write_json(data: Mapping[str, Any], path: Path) -> None:
    text = json.dumps(_json_ready(dict(data)), indent=2, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")


def by_metric(
    rows: Sequence[PathMetrics], controllers: Sequence[str], metrics: Iterable[str]
) -> dict[str, dict[str, np.ndarray]]:
    """``{metric: {controller: values in path order}}``."""
    ordered = sorted(rows, key=lambda r: r.path)
    return {
        m: {
            c: np.array([float(getattr(r, m)) for r in ordered if r.controller == c])
            for c in controllers
        }
        for m in metrics
    }


def write_outputs(
    result: ExperimentResult, layout: Layout, out_dir: Path, *, command: str, workers: int
) -> list[Path]:
    """Write every output of one simulation run into ``out_dir``; return the paths.

    ``command`` is the command line that regenerates the run (it goes into
    every provenance record); ``workers`` is recorded in ``summary.json`` only,
    because it changes the timing but never the results.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    provenance = {"command": command, **result.params}
    written: list[Path] = []

    csv_path = out_dir / FILES["csv"]
    _write_csv(result.metrics, csv_path)
    parquet_path = out_dir / FILES["parquet"]
    _write_metrics_parquet(result.metrics, parquet_path, provenance)
    written += [csv_path, parquet_path]
    for controller, trace in result.traces.items():
        path = out_dir / f"trace-{controller}.parquet"
        _write_trace_parquet(trace.columns, path, provenance)
        written.append(path)

    values = by_metric(result.metrics, result.controllers, METRICS)
    title = (
        f"{layout.name}: {result.params['paths']} paths x {result.params['waypoints']} waypoints"
    )
    written.append(
        plots.boxplots(values, out_dir / FILES["boxplots"], title=title, provenance=provenance)
    )
    written.append(
        plots.heatmaps(
            result.heatmaps,
            layout.physical,
            out_dir / FILES["heatmaps"],
            title=f"{title}: physical position",
            provenance=provenance,
        )
    )
    written.append(
        plots.curvature_histogram(
            values["average_curvature"],
            out_dir / FILES["curvature"],
            title=f"{title}: average curvature rate per path",
            provenance=provenance,
        )
    )

    try:
        cr = complexity_report(layout)
        complexity: dict[str, float] | None = {
            "physical": cr.physical,
            "virtual": cr.virtual,
            "ratio": cr.ratio,
            "spacing": cr.spacing,
        }
    except ValueError:  # a layout too large to sample at the paper's spacing
        complexity = None
    summary = {
        "layout": layout.name,
        "command": command,
        "params": result.params,
        "units": dict(METRICS),
        "controllers": {
            c: {m: describe(values[m][c]) for m in METRICS} for c in result.controllers
        },
        "complexity": complexity,
        "elapsed_s": result.elapsed_s,
        "frames": result.frames,
        "frames_per_s": result.frames / result.elapsed_s if result.elapsed_s > 0 else None,
        "workers": workers,
    }
    summary_path = out_dir / FILES["summary"]
    write_json(summary, summary_path)
    written.append(summary_path)

    run_path = out_dir / FILES["run"]
    files = [p.name for p in (*written, run_path)]
    write_json({"command": command, "params": result.params, "files": files}, run_path)
    written.append(run_path)
    return written


@dataclass(frozen=True, slots=True)
class RunData:
    """One simulation directory read back: its rows and its summary."""

    directory: Path
    layout: str
    controllers: list[str]
    rows: list[PathMetrics]
    summary: dict[str, Any]

    def by_metric(self, metrics: Iterable[str]) -> dict[str, dict[str, np.ndarray]]:
        """``{metric: {controller: values in path order}}``."""
        return by_metric(self.rows, self.controllers, metrics)


def load_run(directory: Path) -> RunData:
    """Read ``metrics.csv`` and ``summary.json`` of a :func:`write_outputs` directory."""
    summary = json.loads((directory / FILES["summary"]).read_text(encoding="utf-8"))
    rows = read_metrics_csv(directory / FILES["csv"])
    return RunData(
        directory=directory,
        layout=str(summary["layout"]),
        controllers=list(summary["controllers"]),
        rows=rows,
        summary=summary,
    )
