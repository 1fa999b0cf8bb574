#!/usr/bin/python3
"""pulsevs.run against the CLI's loop, interleaved (issue 24, item 5).

  PYTHONPATH=build/python /usr/bin/python3 tests/python/bench_run.py [--rounds 7] [SCENARIO]

Per round, in turn: `pulsevs run SCENARIO --out T` (its summary.json: wall_time_s, the loop
alone, and process_time_s, launch to outputs written); a fresh python3 that imports pulsevs
and times its first pulsevs.run (the EGL context made inside the call) and a second one (the
process's vision loop reused); and, in this process, pulsevs.run timed around the call, and
the trace of every mode read as arrays. Prints the best and the median of the rounds, and
the ratios of the best.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import pulsevs

SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FRESH = """
import sys, time, pulsevs
s = pulsevs.load_scenario(sys.argv[1])
t = []
for k in range(2):
    t0 = time.perf_counter(); pulsevs.run(s); t.append(time.perf_counter() - t0)
print(t[0], t[1])
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default=os.path.join(SRC, "assets/scenarios/default.yaml"))
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--binary", default=os.path.join(SRC, "build/bin/pulsevs"))
    a = ap.parse_args()
    s = pulsevs.load_scenario(a.scenario)
    pulsevs.run(s)  # warm: this process's vision loop
    rows = {k: [] for k in ("cli_loop", "cli_process", "py_first", "py_second", "py_call",
                            "py_loop", "py_traces")}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.rounds):
            subprocess.run([a.binary, "run", a.scenario, "--out", tmp], check=True,
                           capture_output=True)
            with open(os.path.join(tmp, "summary.json"), encoding="utf-8") as f:
                j = json.load(f)
            rows["cli_loop"].append(j["wall_time_s"])
            rows["cli_process"].append(j["process_time_s"])
            out = subprocess.run([sys.executable, "-c", FRESH, a.scenario], check=True,
                                 capture_output=True, text=True, env=os.environ).stdout.split()
            rows["py_first"].append(float(out[0]))
            rows["py_second"].append(float(out[1]))
            t0 = time.perf_counter()
            r = pulsevs.run(s)
            rows["py_call"].append(time.perf_counter() - t0)
            rows["py_loop"].append(r.timing["loop_wall_s"])
            t0 = time.perf_counter()
            for mode in r.modes:
                r.trace(mode)
            rows["py_traces"].append(time.perf_counter() - t0)
    best = {k: min(v) for k, v in rows.items()}
    print(f"{os.path.basename(a.scenario)}, {a.rounds} interleaved rounds (s): best, median")
    for k, v in rows.items():
        print(f"  {k:12s} {min(v):.4f}  {sorted(v)[len(v) // 2]:.4f}")
    print(f"pulsevs.run / CLI loop: {best['py_call'] / best['cli_loop']:.3f} "
          f"(in a process that has run before), first call of a process "
          f"{best['py_first'] / best['cli_loop']:.3f}, second {best['py_second'] / best['cli_loop']:.3f}")
    print(f"first call of a process / CLI whole process: {best['py_first'] / best['cli_process']:.3f}")
    print(f"reading every mode's trace: {best['py_traces'] * 1e3:.1f} ms "
          f"({best['py_traces'] / best['py_call'] * 100:.1f} % of the run)")


if __name__ == "__main__":
    main()
