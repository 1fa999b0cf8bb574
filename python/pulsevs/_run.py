"""Runs: one scenario in every mode it asks for, its summary, traces, frames and images."""
import json
import shutil
import tempfile
import weakref
from collections.abc import Mapping
import os

from . import _pulsevs
from ._studies import Rows

__all__ = ["Run", "run"]


class Images(Mapping):
    """The run's dumped images (vision.dump_images_every > 0): {file stem: ndarray}, each
    (H, W, 3) uint8 as the CLI's images/<mode>_<frame>.png, read when first asked for."""

    def __init__(self, folder):
        self._folder = folder
        names = sorted(os.listdir(folder)) if folder and os.path.isdir(folder) else []
        self._paths = {n[:-4]: os.path.join(folder, n) for n in names if n.endswith(".png")}
        self._cache = {}

    def __getitem__(self, name):
        if name not in self._cache:
            self._cache[name] = _pulsevs.read_png(self._paths[name])
        return self._cache[name]

    def __iter__(self):
        return iter(self._paths)

    def __len__(self):
        return len(self._paths)

    def path(self, name):
        """The PNG file of image `name`."""
        return self._paths[name]


class Run:
    """One run of a scenario, kept in memory.

    summary: summary.json's dict without its timings (inputs, tuning, one block per mode);
    timing: the loop's wall time, simulated time, real-time factor (and render/vision time);
    modes: the modes run, in order; trace(mode), frames(mode): {column: 1-D array} (Rows);
    images: the dumped images; out_dir: where the CLI's files went (None when not asked).
    """

    def __init__(self, run, tmp=None):
        self._run = run
        self._summary = None
        self.out_dir = run.out_dir or None
        self.images = Images(run.images_dir)
        if tmp is not None:  # dumped images of a run without out_dir: removed with the Run
            self._finalizer = weakref.finalize(self, shutil.rmtree, tmp, True)

    @property
    def summary(self):
        if self._summary is None:
            self._summary = json.loads(self._run.summary_json)
        return self._summary

    @property
    def timing(self):
        return self._run.timing

    @property
    def modes(self):
        """The modes the scenario asked for, in order."""
        return self._run.modes

    @property
    def traced(self):
        """The modes with a trace: modes, and the ideal reference gain run of a run through
        images (its ripple against the ideal)."""
        return self._run.traced

    def trace(self, mode):
        """The per-tick trace of `mode` (trace_<mode>.csv's columns, in order): {name: 1-D
        array}, float64 (NaN where the CSV cell is empty; vision_status as str), equal to the
        CLI's CSV bit for bit, as a Rows (.nrows, .to_pandas()). Each call copies the run's
        numbers once into new arrays."""
        return Rows(self._run.trace(mode))

    def frames(self, mode):
        """The per-frame log of `mode` (runs through images; frames_<mode>.csv's columns):
        frame, in_view and features as int64, status and filter as str, the rest float64."""
        return Rows(self._run.frames(mode))

    def __repr__(self):
        return f"<pulsevs.Run of '{self.summary['inputs']['scenario']}': {', '.join(self.modes)}>"


def run(scenario, out_dir=None, timings=True):
    """Runs `scenario` (a Scenario or a scenario file's path) in every mode it asks for and
    returns the Run, kept in memory. With out_dir, writes `pulsevs run --out out_dir`'s files
    there too (summary.json with its timings unless timings=False, traces, frames, images),
    as one set. The GIL is released while it runs."""
    if isinstance(scenario, (str, os.PathLike)):
        scenario = _pulsevs.load_scenario(os.fspath(scenario))
    if not isinstance(scenario, _pulsevs.Scenario):
        raise TypeError(f"run: expected a pulsevs.Scenario or a scenario file's path, got "
                        f"{type(scenario).__name__}")
    tmp = None
    if out_dir is None and scenario.dumps_images:
        tmp = tempfile.mkdtemp(prefix="pulsevs-images-")
    try:
        r = _pulsevs._run(scenario, None if out_dir is None else os.fspath(out_dir), tmp or "",
                          timings)
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, True)
        raise
    return Run(r, tmp)
