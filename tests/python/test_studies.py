"""The studies from Python against the CLI: sweep's, vary's and table's rows equal the CLI's
CSV bit for bit, typed per column; sweep with 2 workers in a process that has rendered;
dotted overrides of a study equal the same keys in its file (and --resume tells them
apart); bad input is a ValueError with the CLI's one-line message; the GIL is released."""
import csv
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import pulsevs

SRC = os.environ.get("PULSEVS_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))
BIN = os.environ.get("PULSEVS_BINARY", os.path.join(SRC, "build", "bin", "pulsevs"))
SMOKE = os.path.join(SRC, "assets", "studies", "smoke.yaml")
SCENARIOS = os.path.join(SRC, "assets", "scenarios")
SWEEP_INTS = {"run_id", "latency_frames", "seed", "n_ticks", "frames", "frames_invalid",
              "first_turn"}


def cli(*args, **kw):
    return subprocess.run([BIN, *map(str, args)], check=True, capture_output=True, text=True,
                          **kw)


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_rows_equal_csv(rows, path):
    """Every column of `rows` is the CSV's column, in order, parsed as its dtype says: floats
    bit for bit (an empty field NaN), integers, booleans and text exactly."""
    header, body = read_csv(path)
    assert list(rows) == header
    assert rows.nrows == len(body)
    for k, name in enumerate(header):
        a, cells = rows[name], [r[k] for r in body]
        assert a.ndim == 1, name
        if a.dtype == np.float64:
            b = np.array([float(c) if c not in ("", "null") else np.nan for c in cells])
            assert np.array_equal(np.isnan(a), np.isnan(b)), name
            assert np.array_equal(a.view(np.int64)[~np.isnan(a)],
                                  b.view(np.int64)[~np.isnan(b)]), name
        elif a.dtype == np.int64:
            assert a.tolist() == [int(c) for c in cells], name
        elif a.dtype == np.bool_:
            assert a.tolist() == [c == "true" for c in cells], name
        else:
            assert a.dtype.kind == "U", (name, a.dtype)
            assert a.tolist() == cells, name


@pytest.fixture(scope="module")
def cli_smoke(tmp_path_factory):
    """The CLI's sweep of smoke.yaml with one worker."""
    out = tmp_path_factory.mktemp("cli") / "smoke"
    cli("sweep", SMOKE, "--out", out, "--jobs", 1)
    return out


def test_sweep_rows_equal_the_clis_results_csv(cli_smoke, tmp_path):
    rows = pulsevs.sweep(SMOKE, jobs=2, out_dir=tmp_path / "py")
    assert_rows_equal_csv(rows, cli_smoke / "results.csv")
    assert (tmp_path / "py" / "results.csv").read_bytes() == (
        cli_smoke / "results.csv").read_bytes()
    for name, a in rows.items():
        want = "U" if name in ("mode", "status") else "i" if name in SWEEP_INTS else "f"
        assert a.dtype.kind == want, name
    assert rows.nrows == 12 and rows.report["rows"] == 12 and rows.report["workers"] == 2
    assert rows.report["grid_points"] == 4 and rows.report["ran"] == 4
    assert rows.markdown is None


def test_sweep_with_two_workers_in_a_process_that_has_rendered(cli_smoke, tmp_path):
    # A fresh process: render through the vision loop, then sweep on 2 forked workers (which
    # aborted before: the workers would have hung on the parent's Mesa threads).
    script = f"""
import pulsevs
s = pulsevs.load_scenario({os.path.join(SCENARIOS, 'default.yaml')!r}, **{{"run.max_time_s": 0.2}})
pulsevs.run(s, out_dir={str(tmp_path / 'run')!r})
r = pulsevs.sweep({SMOKE!r}, jobs=2, out_dir={str(tmp_path / 'py')!r})
assert r.report["workers"] == 2
pulsevs.run(s, out_dir={str(tmp_path / 'run2')!r})  # and renders again
"""
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120)
    assert (tmp_path / "py" / "results.csv").read_bytes() == (
        cli_smoke / "results.csv").read_bytes()


def test_sweep_overrides_equal_the_same_keys_in_the_study_file(tmp_path):
    keys = {"grid.noise_sigma": [2], "grid.seeds": [3], "max_time_s": 0.5}
    rows = pulsevs.sweep(SMOKE, out_dir=tmp_path / "py", **keys)
    with open(SMOKE, encoding="utf-8") as f:
        text = f.read()
    study = tmp_path / "study.yaml"
    study.write_text(text.replace("../scenarios/default.yaml",
                                  os.path.join(SCENARIOS, "default.yaml"))
                     .replace("noise_sigma: [0, 2]", "noise_sigma: [2]")
                     .replace("seeds: {first: 1, count: 2}", "seeds: [3]")
                     .replace("max_time_s: 1.0", "max_time_s: 0.5"))
    cli("sweep", study, "--out", tmp_path / "cli")
    assert_rows_equal_csv(rows, tmp_path / "cli" / "results.csv")
    assert rows["seed"].tolist() == [3, 3, 3] and rows["n_ticks"].tolist() == [250] * 3
    manifest = json.loads((tmp_path / "py" / "sweep.json").read_text())
    assert manifest["overrides"] == {k: json.dumps(v) for k, v in keys.items()}
    again = pulsevs.sweep(SMOKE, out_dir=tmp_path / "py", resume=True, **keys)
    assert again.report["skipped_finished"] == 1 and again.report["ran"] == 0
    assert_rows_equal_csv(again, tmp_path / "cli" / "results.csv")
    with pytest.raises(ValueError, match="holds a different sweep"):
        pulsevs.sweep(SMOKE, out_dir=tmp_path / "py", resume=True, **{"grid.seeds": [4]})


def cli_error(*args):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    return r.stderr.strip()


def test_bad_input_is_a_value_error_with_the_clis_message(tmp_path):
    cases = [
        (lambda: pulsevs.sweep(SMOKE, jobs=0, out_dir=tmp_path / "a"),
         ("sweep", SMOKE, "--out", tmp_path / "a", "--jobs", 0)),
        (lambda: pulsevs.sweep(tmp_path / "missing.yaml", out_dir=tmp_path / "b"),
         ("sweep", tmp_path / "missing.yaml", "--out", tmp_path / "b")),
        (lambda: pulsevs.vary(tmp_path / "missing.yaml", out_dir=tmp_path / "c"),
         ("vary", tmp_path / "missing.yaml", "--out", tmp_path / "c")),
    ]
    for call, args in cases:
        with pytest.raises(pulsevs.InputError) as e:
            call()
        assert isinstance(e.value, ValueError)
        assert "pulsevs: error: " + str(e.value) == cli_error(*args)
    with pytest.raises(ValueError, match="grid.noise_sigma"):
        pulsevs.sweep(SMOKE, **{"grid.noise_sigma": [-1]})
    with pytest.raises(ValueError, match="colour"):
        pulsevs.sweep(SMOKE, **{"colour": "red"})
    with pytest.raises(ValueError, match="--shard"):
        pulsevs.sweep(SMOKE, shard=(3, 2))
    with pytest.raises(ValueError, match="--index"):
        pulsevs.table(index="paper")


VARY = """base: {base}
vary:
  control.lambda: [1, 2]
  control.quantization: [nearest, floor]
set: {{run.max_time_s: 0.5, initial.paper_case: [10, 10, 30]}}
"""


def test_vary_rows_and_table_equal_the_clis(tmp_path):
    study = tmp_path / "vary.yaml"
    study.write_text(VARY.format(base=os.path.join(SCENARIOS, "paper.yaml")))
    rows = pulsevs.vary(study, out_dir=tmp_path / "py")
    cli("vary", study, "--out", tmp_path / "cli")
    assert_rows_equal_csv(rows, tmp_path / "cli" / "results.csv")
    assert rows.markdown == (tmp_path / "cli" / "table.md").read_text()
    for name in ("results.csv", "table.md"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert rows["variant"].dtype == np.int64 and rows["mode"].dtype.kind == "U"
    assert rows["control.lambda"].tolist() == [1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2]
    assert rows["control.quantization"].dtype.kind == "U"
    assert rows["epsilon_table"].dtype == np.float64


def test_table_rows_equal_the_clis_table_csv(tmp_path):
    for index in ("table", "literal"):
        rows = pulsevs.table(index=index, out_dir=tmp_path / index)
        cli("table", "--index", index, "--out", tmp_path / ("cli-" + index))
        assert_rows_equal_csv(rows, tmp_path / ("cli-" + index) / "table.csv")
        assert rows.markdown == (tmp_path / ("cli-" + index) / "table.md").read_text()
        assert [str(a.dtype) for a in rows.values()] == ["float64"] * 4 + ["<U3"] + [
            "float64"] * 2 + ["int64"]


def test_vision_table_rows_equal_the_clis_table_csv(tmp_path):
    # The paper's vision scenario, shortened to 0.2 s on the 640x480 camera (a second).
    with open(os.path.join(SCENARIOS, "paper-vision.yaml"), encoding="utf-8") as f:
        text = f.read()
    text = text.replace("max_time_s: 0 ", "max_time_s: 0.2 ").replace(
        "wide-1280x960", "default-640x480").replace("msaa: 4 ", "msaa: 0 ")
    scenario = tmp_path / "pv.yaml"
    scenario.write_text(text)
    rows = pulsevs.table(vision=True, scenario=scenario, seeds=1, jobs=2)
    cli("table", "--vision", "--scenario", scenario, "--seeds", 1, "--out", tmp_path / "cli")
    assert_rows_equal_csv(rows, tmp_path / "cli" / "table.csv")
    assert rows["note"].dtype.kind == "U" and rows["frames"].dtype == np.int64


def test_the_gil_is_released_while_a_study_runs():
    ticks, done = [], threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.02)
    t0 = time.monotonic()
    pulsevs.sweep(SMOKE)
    t1 = time.monotonic()
    done.set()
    t.join()
    during = [x for x in ticks if t0 < x < t1]
    # Held, the GIL would let the counter tick at most once during the sweep (switch interval
    # 5 ms: it is asked for back, but never given up by C++ that does not return); released, it
    # ticks every few ms, fewer only on a machine too loaded to wake it: 10 is far from both.
    assert t1 - t0 > 0.2 and len(during) >= 10, (t1 - t0, len(during))


def test_to_pandas(cli_smoke):
    pandas = pytest.importorskip("pandas")
    rows = pulsevs.sweep(SMOKE)
    df = rows.to_pandas()
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == list(rows) and len(df) == rows.nrows
    for name in rows:
        assert np.array_equal(df[name].to_numpy(), rows[name], equal_nan=rows[name].dtype.kind
                              == "f"), name
    # (pandas' own default float parser is not exact to the last bit: round_trip is.)
    ref = pandas.read_csv(cli_smoke / "results.csv", float_precision="round_trip")
    for name in ("epsilon_table", "delta_table_vs_ideal", "final_rotation_error_rad"):
        assert np.array_equal(df[name].to_numpy(), ref[name].to_numpy()), name
