"""The studies: sweep, vary and the paper's table, their rows as columns.

Each returns a Rows: a dict {column: 1-D NumPy array} in the order of the CLI's CSV (sweep's
results.csv, vary's results.csv, table's table.csv), equal to the CLI's file bit for bit
(numbers float64, counts and ids int64, text str; an empty CSV field is NaN), with
.to_pandas() for a pandas.DataFrame where pandas is installed.
"""
import json
import os
import shutil
import tempfile
from typing import Any, Optional, Tuple, Union

from . import _pulsevs

Path = Union[str, "os.PathLike[str]"]

__all__ = ["Rows", "sweep", "vary", "table"]


class Rows(dict):
    """A study's rows by column: {name: 1-D array}, in the CLI's CSV column order.

    `report`: sweep's report, the dict `pulsevs sweep` prints (runs, wall and CPU seconds,
    workers); `markdown`: vary's and table's table.md text (None for a sweep).
    """

    def __init__(self, columns, report=None, markdown=None):
        super().__init__(columns)
        self.report = report
        self.markdown = markdown

    @property
    def nrows(self):
        """The number of rows (len() is the number of columns, as for any dict)."""
        return len(next(iter(self.values()))) if self else 0

    def to_pandas(self):
        """The rows as a pandas.DataFrame, columns in the CSV's order (ImportError when
        pandas is not installed)."""
        import pandas

        return pandas.DataFrame(dict(self), columns=list(self))


def _path(p):
    return "" if p is None else os.fspath(p)


def sweep(study: Path, jobs: int = 1, out_dir: Optional[Path] = None,
          shard: Optional[Tuple[int, int]] = None, resume: bool = False,
          **overrides: Any) -> "Rows":
    """Runs a sweep study (`pulsevs sweep STUDY --out OUT_DIR --jobs JOBS`) and returns its
    results.csv rows.

    `study`: a study file (assets/studies/*.yaml); dotted keys of it set over the file's, as
    keyword arguments, validated as the file is: sweep(p, **{"grid.noise_sigma": [0, 8],
    "grid.seeds": [1], "max_time_s": 2}). `jobs`: worker processes (1: this process); they
    may run in a process that has rendered, once no Renderer of it is alive (RuntimeError
    otherwise). `out_dir`: where the CLI's outputs go (sweep.json, parts/, results.csv,
    timing.csv), a new or empty folder, or a sweep's own with `resume=True`; None: a
    temporary folder, removed. `shard`: (K, N), the grid points with index % N == K - 1.
    Raises pulsevs.InputError (a ValueError) with the CLI's message on bad input. The
    result's `.report` is the dict the CLI prints.
    """
    k, n = (1, 1) if shard is None else shard
    tmp = tempfile.mkdtemp(prefix="pulsevs-sweep-") if out_dir is None else None
    try:
        out = os.path.join(tmp, "sweep") if tmp else _path(out_dir)
        # In key order: the same overrides given in another order are the same study (its
        # fingerprint, which resume compares).
        columns, report = _pulsevs._sweep(_path(study), out, int(jobs), (int(k), int(n)),
                                          bool(resume), dict(sorted(overrides.items())))
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
    report = json.loads(report)
    if tmp:
        report["out"] = report["results"] = None
    return Rows(columns, report=report)


def vary(study: Path, out_dir: Optional[Path] = None) -> "Rows":
    """Runs a vary study (`pulsevs vary STUDY`) and returns its results.csv rows (one per
    variant and mode; the varied keys' and the summary's columns, typed from their values),
    with table.md as `.markdown`. With `out_dir`, results.csv and table.md are written there
    as the CLI's --out does."""
    columns, markdown = _pulsevs._vary(_path(study), _path(out_dir))
    return Rows(columns, markdown=markdown)


def table(vision: bool = False, scenario: Optional[Path] = None, index: str = "table",
          seeds: int = 3, jobs: int = 1, out_dir: Optional[Path] = None) -> "Rows":
    """The paper's Tables 1-2 (`pulsevs table`): table.csv's rows (per case and mode: the
    gain ratio, epsilon, delta, the ticks), with table.md as `.markdown`.

    `scenario`: a scenario file over the paper scenario's parameters; `index`: "table" (the
    published convention) or "literal" (eq. 20-21 as written). `vision=True`: through
    rendered images (`pulsevs table --vision`): every observable case as a sweep of `seeds`
    seeds on `jobs` workers, in `out_dir` (None: a temporary folder, removed), the CLI's
    table.csv columns (mean, min and max over the seeds beside the ideal values). Otherwise
    `out_dir`, when given, receives table.csv and table.md."""
    tmp = tempfile.mkdtemp(prefix="pulsevs-table-") if vision and out_dir is None else None
    try:
        out = os.path.join(tmp, "table") if tmp else _path(out_dir)
        columns, markdown = _pulsevs._table(bool(vision), _path(scenario), str(index),
                                            int(seeds), int(jobs), out)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
    return Rows(columns, markdown=markdown)
