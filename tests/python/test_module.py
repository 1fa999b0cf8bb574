"""Runs from Python against the CLI: a run's summary, traces, frames and images equal
`pulsevs run`'s files bit for bit, overrides equal the same keys in a file, out_dir writes the
CLI's files, bad input is a ValueError with the CLI's one-line message."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import pulsevs

SRC = os.environ.get("PULSEVS_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))
BIN = os.environ.get("PULSEVS_BINARY", os.path.join(SRC, "build", "bin", "pulsevs"))
PAPER = os.path.join(SRC, "assets", "scenarios", "paper.yaml")
DEFAULT = os.path.join(SRC, "assets", "scenarios", "default.yaml")


def scenario_file(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def cli_run(path, out):
    subprocess.run([BIN, "run", path, "--out", str(out), "--no-timing"], check=True,
                   capture_output=True)
    with open(out / "summary.json", encoding="utf-8") as f:
        return json.load(f)


def read_csv(path):
    a = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    return a


def assert_columns_equal(arrays, path):
    """Every column of `arrays` equals the CSV's, bit for bit (empty cells: NaN or '')."""
    b = read_csv(path)
    assert list(arrays) == list(b.dtype.names), path
    for name, a in arrays.items():
        c = np.atleast_1d(b[name])
        assert a.shape == c.shape, (path, name)
        if a.dtype.kind == "f":
            assert np.array_equal(a.view(np.int64)[~np.isnan(a)],
                                  c.astype(np.float64).view(np.int64)[~np.isnan(a)]), (path, name)
            assert np.array_equal(np.isnan(a), np.isnan(c.astype(np.float64))), (path, name)
        elif a.dtype.kind == "U":
            assert np.array_equal(a, np.where(c == "", "", c).astype(a.dtype)), (path, name)
        else:
            assert a.dtype == np.int64 and np.array_equal(a, c), (path, name)


def test_summary_and_traces_equal_the_cli(tmp_path):
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n")
    run = pulsevs.run(pulsevs.load_scenario(path))
    cli = cli_run(path, tmp_path / "cli")
    assert run.summary == cli
    assert run.modes == ["gain", "pwm", "pfm"]
    assert run.out_dir is None and len(run.images) == 0
    for mode in run.modes:
        assert_columns_equal(run.trace(mode), tmp_path / "cli" / f"trace_{mode}.csv")
    tr = run.trace("pwm")
    assert tr.nrows == tr["t"].size == cli["modes"]["pwm"]["n_ticks"] + 1
    pd = pytest.importorskip("pandas")
    df = tr.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(tr)
    assert np.array_equal(df["vx"].to_numpy(), tr["vx"])


# Through images with the EKF: the vision columns (estimates empty before the first frame,
# vision_status names), the frames' integer, name and covariance columns, and the dumps.
def test_vision_run_traces_frames_and_images_equal_the_cli(tmp_path):
    over = {"vision.filter": "ekf", "modes": ["pwm"], "run.max_time_s": 1.2,
            "vision.dump_images_every": 10}
    run = pulsevs.run(pulsevs.load_scenario(DEFAULT, **over))
    text = open(DEFAULT, encoding="utf-8").read()
    path = scenario_file(tmp_path, text.replace("modes: [gain, pwm, pfm]", "modes: [pwm]")
                         .replace("max_time_s: 0 ", "max_time_s: 1.2 ")
                         .replace("dump_images_every: 25", "dump_images_every: 10")
                         .replace("  seed: 1\n", "  seed: 1\n  filter: ekf\n"))
    cli = cli_run(path, tmp_path / "cli")
    assert run.summary["modes"] == cli["modes"]
    assert run.summary["inputs"]["max_time_s"] == 1.2
    assert_columns_equal(run.trace("pwm"), tmp_path / "cli" / "trace_pwm.csv")
    frames = run.frames("pwm")
    assert "filt_cov_rz_rz" in frames and frames["frame"].dtype == np.int64
    assert_columns_equal(frames, tmp_path / "cli" / "frames_pwm.csv")
    names = sorted(p[:-4] for p in os.listdir(tmp_path / "cli" / "images"))
    assert list(run.images) == names and {"pwm_00000", "pwm_00010", "pwm_00020"} <= set(names)
    for name in names:
        png = pulsevs.read_png(str(tmp_path / "cli" / "images" / (name + ".png")))
        assert png.shape == (480, 640, 3) and np.array_equal(run.images[name], png)


def test_out_dir_writes_the_clis_files(tmp_path):
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n"
                         "modes: [pfm]\n")
    run = pulsevs.run(path, out_dir=tmp_path / "py", timings=False)
    cli_run(path, tmp_path / "cli")
    for name in ("summary.json", "trace_pfm.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert run.out_dir == str(tmp_path / "py")
    timed = pulsevs.run(path, out_dir=tmp_path / "timed")
    summary = json.loads((tmp_path / "timed" / "summary.json").read_text())
    assert summary["real_time_factor"] > 0 and timed.timing["loop_wall_s"] > 0


def test_overrides_equal_the_same_keys_in_a_file(tmp_path):
    base = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n")
    s = pulsevs.load_scenario(base, **{"control.lambda": 2.0, "modes": ["gain", "pwm"]})
    assert s.modes == ["gain", "pwm"]
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n"
                         "control: {lambda: 2.0}\nmodes: [gain, pwm]\n", "o.yaml")
    a = pulsevs.run(s).summary
    b = pulsevs.run(pulsevs.Scenario(path)).summary
    a["inputs"].pop("scenario_file"), b["inputs"].pop("scenario_file")
    assert a == b


def test_bad_input_is_a_value_error_with_the_clis_message(tmp_path):
    path = scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n"
                         "control: {visibility: wall}\n")
    with pytest.raises(ValueError) as e:
        pulsevs.load_scenario(path)
    assert isinstance(e.value, pulsevs.InputError)
    cli = subprocess.run([BIN, "run", path, "--out", str(tmp_path / "o")], capture_output=True,
                         text=True)
    assert cli.returncode == 2
    assert cli.stderr.strip() == "pulsevs: error: " + str(e.value)
    with pytest.raises(ValueError, match="control.lambda"):
        pulsevs.load_scenario(PAPER, **{"control.lambda": -1})
    run = pulsevs.run(scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n",
                                    "ok.yaml"))
    with pytest.raises(ValueError, match=r"no mode 'psm' in this run \(its traces: gain, pfm, pwm\)"):
        run.trace("psm")
    with pytest.raises(ValueError, match="no vision section"):
        run.frames("pwm")
    out = tmp_path / "a_file"
    out.write_text("x")
    with pytest.raises(ValueError, match="--out"):
        pulsevs.run(PAPER, out_dir=out)  # before any work


# An EGL context is current on one thread at a time: the process's kept vision loop and a
# Renderer are released from their thread after each use, so that runs and renders may come
# from any thread, one after the other (a thread that ended holding a context locked it out).
def test_runs_and_renders_from_any_thread():
    import threading
    s = pulsevs.load_scenario(DEFAULT, **{"modes": ["pwm"], "run.max_time_s": 0.3,
                                          "vision.dump_images_every": 0})
    results = {}

    def in_thread(name, f):
        t = threading.Thread(target=lambda: results.__setitem__(name, f()))
        t.start()
        t.join()

    in_thread("thread", lambda: pulsevs.run(s).summary["modes"])
    main = pulsevs.run(s).summary["modes"]
    in_thread("thread again", lambda: pulsevs.run(s).summary["modes"])
    assert results["thread"] == main == results["thread again"]
    cam, tgt = pulsevs.Camera(), pulsevs.Target()
    r = pulsevs.Renderer(cam, tgt)
    X = pulsevs.paper_case_X_CT(10, 10, 30)
    here = r.render(X)
    in_thread("render", lambda: r.render(X))
    assert np.array_equal(results["render"], here)


# A sweep on 2 workers while another thread keeps making renderers: no display may start
# between the idle ones' release and fork() (a worker would hang on a half-made driver), so
# each sweep either runs or refuses at once (a renderer alive), and none hangs.
RACE = """
import sys, threading, pulsevs
cam, tgt = pulsevs.Camera(), pulsevs.Target()
stop = []
def churn():
    while not stop:
        r = pulsevs.Renderer(cam, tgt); del r
t = threading.Thread(target=churn); t.start()
ran = refused = 0
for i in range(4):
    try:
        pulsevs.sweep(sys.argv[1], jobs=2, **{"grid.noise_sigma": [0]}); ran += 1
    except RuntimeError as e:
        assert "live renderer" in str(e), e; refused += 1
stop.append(1); t.join()
print(ran, refused)
"""


def test_a_sweep_forks_safely_while_another_thread_renders():
    smoke = os.path.join(SRC, "assets", "studies", "smoke.yaml")
    out = subprocess.run([sys.executable, "-c", RACE, smoke], capture_output=True, text=True,
                         timeout=240, env=os.environ)
    assert out.returncode == 0, out.stderr
    ran, refused = map(int, out.stdout.split())
    assert ran + refused == 4


def test_the_stubs_name_everything_the_extension_has():
    import ast
    from pulsevs import _pulsevs
    stub = os.path.join(os.path.dirname(_pulsevs.__file__), "_pulsevs.pyi")
    tree = ast.parse(open(stub, encoding="utf-8").read())
    named = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    have = {n for n in dir(_pulsevs) if not n.startswith("__")}
    assert have - named == set()
    for name in have:  # and every binding says what it is
        assert getattr(_pulsevs, name).__doc__, name


# The build tree's module in a fresh virtual environment of Debian's python3 (seeing Debian's
# NumPy), with the one documented PYTHONPATH.
def test_imports_in_a_fresh_virtual_environment(tmp_path):
    import pulsevs as here
    build_python = os.path.dirname(os.path.dirname(here.__file__))
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", "--without-pip",
                    str(tmp_path / "venv")], check=True)
    code = ("import pulsevs; r = pulsevs.run(pulsevs.load_scenario(%r, **{'modes': ['pwm']}));"
            "print(pulsevs.__file__, r.summary['modes']['pwm']['status'], r.trace('pwm').nrows)"
            % scenario_file(tmp_path, "name: t\ninitial: {paper_case: [10, 10, 30]}\n"))
    env = dict(os.environ, PYTHONPATH=build_python)
    out = subprocess.run([str(tmp_path / "venv" / "bin" / "python"), "-c", code], env=env,
                         capture_output=True, text=True, check=True).stdout.split()
    assert out[0].startswith(build_python) and out[1] == "converged" and int(out[2]) > 100
