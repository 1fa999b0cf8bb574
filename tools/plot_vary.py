#!/usr/bin/python3
"""Plots a `pulsevs vary` result: each column of table.md against the last varied key.

    /usr/bin/python3 tools/plot_vary.py DIR      # reads DIR/results.csv and DIR/table.md

Writes DIR/vary.png: one panel per numeric column of table.md, the last varied key on the x
axis (log scale when all its values are positive numbers spanning more than a decade), one
line per mode and value of the other varied keys. Headless (Agg backend).
"""
import csv
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"gain": "k", "pwm": "tab:red", "pfm": "tab:blue", "pfm-grid": "tab:green"}


def number(text):
    try:
        v = float(text)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def table_columns(path):
    with open(path, encoding="utf-8") as f:
        head = f.readline()
    cells = [c.strip() for c in head.strip().strip("|").split("|")]
    return cells[cells.index("mode") + 1:] if "mode" in cells else []


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = argv[1]
    rpath, tpath = os.path.join(d, "results.csv"), os.path.join(d, "table.md")
    if not (os.path.isfile(rpath) and os.path.isfile(tpath)):
        print(f"plot_vary: {d}: no results.csv and table.md", file=sys.stderr)
        return 2
    with open(rpath, encoding="utf-8", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    axes_keys = header[1:header.index("mode")]
    xkey, others = axes_keys[-1], axes_keys[:-1]
    cols = [c for c in table_columns(tpath) if c in header]
    cols = [c for c in cols if any(number(r[header.index(c)]) is not None for r in rows)]
    if not cols:
        print("plot_vary: no numeric column to plot", file=sys.stderr)
        return 2
    xs_text = []
    for r in rows:
        if r[header.index(xkey)] not in xs_text:
            xs_text.append(r[header.index(xkey)])
    xs_num = [number(x) for x in xs_text]
    numeric = all(x is not None for x in xs_num)
    logx = numeric and min(xs_num) > 0 and max(xs_num) / min(xs_num) > 10
    ncol = 2 if len(cols) > 1 else 1
    nrow = (len(cols) + ncol - 1) // ncol
    fig, panels = plt.subplots(nrow, ncol, figsize=(6.5 * ncol, 3.4 * nrow), squeeze=False)
    for p, c in zip(panels.flat, cols):
        lines = defaultdict(list)
        for r in rows:
            label = " ".join([r[header.index("mode")]] +
                             [os.path.basename(r[header.index(k)]) for k in others])
            x = r[header.index(xkey)]
            y = number(r[header.index(c)])
            if y is not None:
                lines[(r[header.index("mode")], label)].append(
                    (xs_num[xs_text.index(x)] if numeric else xs_text.index(x), y))
        for i, ((mode, label), pts) in enumerate(sorted(lines.items(), key=lambda kv: kv[0][1])):
            pts.sort()
            p.plot([a for a, _ in pts], [b for _, b in pts], marker="o", ms=3, lw=1,
                   color=STYLE.get(mode), ls=["-", "--", ":", "-."][i // 4 % 4], label=label)
        if logx:
            p.set_xscale("log")
        if not numeric:
            p.set_xticks(range(len(xs_text)), [os.path.basename(x) for x in xs_text])
        ys = [b for pts in lines.values() for _, b in pts]
        if ys and min(ys) > 0 and max(ys) / min(ys) > 100:
            p.set_yscale("log")
        p.set_xlabel(xkey)
        p.set_title(c, fontsize=10)
    for p in list(panels.flat)[len(cols):]:
        p.axis("off")
    panels.flat[0].legend(fontsize=7)
    fig.tight_layout()
    out = os.path.join(d, "vary.png")
    tmp = os.path.join(d, ".vary.tmp.png")
    fig.savefig(tmp, dpi=100)
    os.replace(tmp, out)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
