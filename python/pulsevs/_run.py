"""Runs: one scenario, its summary, traces and frames (WORK IN PROGRESS, issue 24)."""
import json
import os
import tempfile

import numpy as np

from . import _pulsevs


class Run:
    """One run of a scenario: `summary` (summary.json's dict), `trace(mode)`, `frames(mode)`."""

    def __init__(self, run):
        self._run = run
        self.summary = json.loads(run.summary_json)
        self.dir = run.dir

    def _csv(self, name):
        path = os.path.join(self.dir, name)
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no such file (mode not run?)")
        a = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
        return {n: np.atleast_1d(a[n]) for n in a.dtype.names}

    def trace(self, mode):
        """The per-tick trace of `mode` as a dict of 1-D arrays (trace_<mode>.csv's columns)."""
        return self._csv(f"trace_{mode}.csv")

    def frames(self, mode):
        """The per-frame log of `mode` (runs through images), as trace() does."""
        return self._csv(f"frames_{mode}.csv")


def run(scenario, out_dir=None):
    """Runs `scenario` (every mode) and returns its Run; files go to out_dir (a temporary
    folder kept with the Run when None)."""
    if out_dir is None:
        out_dir = tempfile.mkdtemp(prefix="pulsevs-run-")
    return Run(_pulsevs._run_into(scenario, out_dir))
