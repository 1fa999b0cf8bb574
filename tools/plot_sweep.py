#!/usr/bin/python3
"""Plots a `pulsevs sweep` result: ripple indices against image noise sigma, per mode.

    /usr/bin/python3 tools/plot_sweep.py DIR      # reads DIR/results.csv

Writes DIR/sweep_ripple.png: epsilon and Delta (table convention), true and estimated
(what the controller believes), and both against the ideal noise-free gain run; mean over
the seeds (and any other grid axes) with min-max bars. When the study has σ = 0 and a gain
mode, also DIR/sweep_crossover.png, one panel per case: the gain run's deviation from the
ideal noise-free gain run (the noise-driven deviation, epsilon_table_vs_ideal) against σ,
each modulated mode's own ripple (its epsilon_table at σ = 0) as a level, and the crossover
σ* where the two meet (log-linear interpolation), printed too; a case whose runs turned both
ways (first_turn, at θ = π) gets one line per branch.
"""
import csv
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [
    ("epsilon_table", "ε true (vs gain run)"),
    ("epsilon_table_estimated", "ε estimated (vs gain run)"),
    ("epsilon_table_vs_ideal", "ε true vs ideal gain run"),
    ("delta_table", "Δ true (vs gain run)"),
    ("delta_table_estimated", "Δ estimated (vs gain run)"),
    ("delta_table_vs_ideal", "Δ true vs ideal gain run"),
]


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_sweep.py DIR")
    d = sys.argv[1]
    path = os.path.join(d, "results.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(path + ": no rows")
    modes = []
    for r in rows:
        if r["mode"] not in modes:
            modes.append(r["mode"])
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    for ax, (col, title) in zip(axes.flat, PANELS):
        for mode in modes:
            by_sigma = defaultdict(list)
            for r in rows:
                # Log axes: zeros (the gain run against itself) are left out.
                if r["mode"] == mode and r[col] != "" and float(r[col]) > 0:
                    by_sigma[float(r["noise_sigma"])].append(float(r[col]))
            if not by_sigma:
                continue
            xs = sorted(by_sigma)
            mean = [sum(by_sigma[x]) / len(by_sigma[x]) for x in xs]
            lo = [max(0.0, m - min(by_sigma[x])) for m, x in zip(mean, xs)]
            hi = [max(0.0, max(by_sigma[x]) - m) for m, x in zip(mean, xs)]
            ax.errorbar(xs, mean, yerr=[lo, hi], marker="o", capsize=3, label=mode,
                        color="C%d" % modes.index(mode))
        ax.set_yscale("log")
        ax.set_title(title)
        ax.set_xlabel("image noise σ (gray levels)")
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle("pulsevs sweep: ripple against image noise (mean over seeds, min-max bars)")
    fig.tight_layout()
    out = os.path.join(d, "sweep_ripple.png")
    fig.savefig(out, dpi=100)
    print(out)
    crossover(d, rows, modes)


def mean(v):
    return sum(v) / len(v)


def crossing(xs, ys, level):
    """The first σ where the (increasing) curve reaches level, interpolated in log y."""
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if y0 < level <= y1 and y0 > 0:
            return x0 + (x1 - x0) * math.log(level / y0) / math.log(y1 / y0)
    return None


def crossover(d, rows, modes):
    if "gain" not in modes or not any(float(r["noise_sigma"]) == 0 for r in rows):
        return
    case = lambda r: "(%s, %s, %s)" % (r["phi_xf_deg"], r["phi_yf_deg"], r["phi_z_deg"])
    cases = []
    for r in rows:
        if case(r) not in cases:
            cases.append(case(r))
    fig, axes = plt.subplots(1, len(cases), figsize=(6.5 * len(cases), 4.5), squeeze=False)
    for ax, c in zip(axes[0], cases):
        rc = [r for r in rows if case(r) == c]
        levels = {}
        for m in modes:
            if m == "gain":
                continue
            v = [float(r["epsilon_table"]) for r in rc
                 if r["mode"] == m and float(r["noise_sigma"]) == 0 and r["epsilon_table"]]
            if v:
                levels[m] = mean(v)
        turns = sorted({r.get("first_turn", "0") for r in rc if r["mode"] == "gain"})
        for turn in turns:
            by = defaultdict(list)
            for r in rc:
                if (r["mode"] == "gain" and r.get("first_turn", "0") == turn and
                        r["epsilon_table_vs_ideal"]):
                    by[float(r["noise_sigma"])].append(float(r["epsilon_table_vs_ideal"]))
            xs = sorted(by)
            ys = [mean(by[x]) for x in xs]
            label = "gain vs ideal" + ("" if len(turns) == 1 else " (turn %s)" % turn)
            ax.plot(xs, ys, "k-o" if turn in ("1", "0") else "k--s", ms=4, label=label)
            for m, level in levels.items():
                s = crossing(xs, ys, level)
                if s is not None:
                    ax.axvline(s, color="C%d" % modes.index(m), ls=":", lw=1)
                    print("crossover %s %s%s: sigma* = %.3g" %
                          (c, m, "" if len(turns) == 1 else " turn " + turn, s))
        for m, level in levels.items():
            ax.axhline(level, color="C%d" % modes.index(m), ls="--", lw=1,
                       label="%s ripple (σ = 0)" % m)
        ax.set_yscale("log")
        ax.set_xlabel("image noise σ (gray levels)")
        ax.set_ylabel("ε (table convention)")
        ax.set_title("case " + c)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Noise-driven deviation against each mode's ripple: crossovers σ* (dotted)")
    fig.tight_layout()
    out = os.path.join(d, "sweep_crossover.png")
    fig.savefig(out, dpi=100)
    print(out)


if __name__ == "__main__":
    main()
