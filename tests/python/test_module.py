"""The Python module against the CLI (WORK IN PROGRESS, issue 24): a run's summary and traces
equal `pulsevs run`'s files, overrides equal the same keys in a file, bad input is a
ValueError with the CLI's one-line message."""
import json
import os
import subprocess

import numpy as np
import pytest

import pulsevs

SRC = os.environ.get("PULSEVS_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))
BIN = os.environ.get("PULSEVS_BINARY", os.path.join(SRC, "build", "bin", "pulsevs"))
PAPER = os.path.join(SRC, "assets", "scenarios", "paper.yaml")
TIMING = {"wall_time_s", "real_time_factor", "simulated_s", "process_time_s",
          "process_real_time_factor", "first_frame_after_launch_s", "loop_wall_s"}


def scenario_file(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return str(p)


def cli_run(path, out):
    subprocess.run([BIN, "run", path, "--out", str(out)], check=True, capture_output=True)
    with open(out / "summary.json", encoding="utf-8") as f:
        return json.load(f)


def test_summary_and_traces_equal_the_cli(tmp_path):
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n")
    run = pulsevs.run(pulsevs.load_scenario(path), out_dir=str(tmp_path / "py"))
    cli = cli_run(path, tmp_path / "cli")
    assert run.summary["modes"] == cli["modes"]
    assert run.summary["tuning"] == cli["tuning"]
    for mode in ("gain", "pwm", "pfm"):
        a = run.trace(mode)
        with open(tmp_path / "cli" / f"trace_{mode}.csv", encoding="utf-8") as f:
            b = np.genfromtxt(f, delimiter=",", names=True, dtype=None, encoding="utf-8")
        assert list(a) == list(b.dtype.names)
        for name in a:
            assert np.array_equal(a[name], b[name]), (mode, name)


def test_overrides_equal_the_same_keys_in_a_file(tmp_path):
    base = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n")
    s = pulsevs.load_scenario(base, **{"control.lambda": 2.0, "modes": ["gain", "pwm"]})
    a = pulsevs.run(s, out_dir=str(tmp_path / "a")).summary
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n"
                         "control: {lambda: 2.0}\nmodes: [gain, pwm]\n")
    b = pulsevs.run(pulsevs.load_scenario(path), out_dir=str(tmp_path / "b")).summary
    assert a["modes"] == b["modes"]
    assert list(a["modes"]) == ["gain", "pwm"]


def test_bad_input_is_a_value_error_with_the_clis_message(tmp_path):
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n"
                         "control: {visibility: wall}\n")
    with pytest.raises(ValueError) as e:
        pulsevs.load_scenario(path)
    cli = subprocess.run([BIN, "run", path, "--out", str(tmp_path / "o")], capture_output=True,
                         text=True)
    assert cli.returncode == 2
    assert cli.stderr.strip() == "pulsevs: error: " + str(e.value)
    with pytest.raises(ValueError, match="control.lambda"):
        pulsevs.load_scenario(PAPER, **{"control.lambda": -1})
