#!/usr/bin/env python3
"""Consistency of the pose filter over seeded runs, from their frames_<mode>.csv.

Usage: tools/filter_nees.py [--mode MODE] RUN_DIR... (each a `pulsevs run --out` of the same
scenario with vision.filter: ekf and another vision.seed).

Per frame index k present in every run, the mean over the N runs of the normalized estimation
error squared, e^T P^-1 e with e = (t - t_hat, thetau(R R_hat^T)) from the true and the filter's
pose columns and P from the filt_cov_* columns (the measurement's too, from est_* and
meas_cov_*). A consistent filter's mean lies in [chi2_{6N}(0.025), chi2_{6N}(0.975)] / N with
probability 0.95 at each frame (Bar-Shalom, Li and Kirubarajan 2001): the fraction of frames
inside that band should be about 0.95. Prints, for the measurement and the filter: the band,
the fraction inside, below and above it, and the mean NEES over frames.
"""
import argparse
import csv
import math
import os
import sys

AXES = ["tx", "ty", "tz", "rx", "ry", "rz"]


def rotation(u):
    th = math.sqrt(sum(x * x for x in u))
    if th < 1e-300:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    k = [x / th for x in u]
    c, s, v = math.cos(th), math.sin(th), 1.0 - math.cos(th)
    return [[c + k[0] * k[0] * v, k[0] * k[1] * v - k[2] * s, k[0] * k[2] * v + k[1] * s],
            [k[1] * k[0] * v + k[2] * s, c + k[1] * k[1] * v, k[1] * k[2] * v - k[0] * s],
            [k[2] * k[0] * v - k[1] * s, k[2] * k[1] * v + k[0] * s, c + k[2] * k[2] * v]]


def log_rotation(R):
    c = max(-1.0, min(1.0, (R[0][0] + R[1][1] + R[2][2] - 1.0) / 2.0))
    th = math.acos(c)
    w = [R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1]]
    f = 0.5 if th < 1e-8 else th / (2.0 * math.sin(th))  # errors are small: far from pi
    return [f * x for x in w]


def solve(P, e):
    """P^-1 e by Gaussian elimination with partial pivoting (6 x 6)."""
    n = len(e)
    a = [row[:] + [e[i]] for i, row in enumerate(P)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(a[r][c]))
        a[c], a[p] = a[p], a[c]
        if a[c][c] == 0.0:
            return None
        for r in range(c + 1, n):
            f = a[r][c] / a[c][c]
            for j in range(c, n + 1):
                a[r][j] -= f * a[c][j]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (a[r][n] - sum(a[r][j] * x[j] for j in range(r + 1, n))) / a[r][r]
    return x


def nees(row, pose, cov):
    cells = [row[pose + a] for a in AXES] + [row[f"{cov}{AXES[i]}_{AXES[j]}"]
                                             for i in range(6) for j in range(i, 6)]
    if any(c == "" for c in cells):
        return None
    t = [float(row[a]) for a in AXES[:3]]
    u = [float(row[a]) for a in AXES[3:]]
    te = [float(row[pose + a]) for a in AXES[:3]]
    ue = [float(row[pose + a]) for a in AXES[3:]]
    R, Re = rotation(u), rotation(ue)
    RRt = [[sum(R[i][k] * Re[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    e = [t[i] - te[i] for i in range(3)] + log_rotation(RRt)
    P = [[0.0] * 6 for _ in range(6)]
    for i in range(6):
        for j in range(i, 6):
            P[i][j] = P[j][i] = float(row[f"{cov}{AXES[i]}_{AXES[j]}"])
    x = solve(P, e)
    return None if x is None else sum(a * b for a, b in zip(e, x))


def chi2_quantile(k, z):
    a = 2.0 / (9.0 * k)  # Wilson-Hilferty
    return k * (1.0 - a + z * math.sqrt(a)) ** 3


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", default="gain")
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    per_run = []
    for d in a.runs:
        path = os.path.join(d, f"frames_{a.mode}.csv")
        try:
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
        except OSError as e:
            sys.exit(f"filter_nees.py: {path}: {e.strerror}")
        if rows and "filt_tx" not in rows[0]:
            sys.exit(f"filter_nees.py: {path}: no filter columns (vision.filter: ekf?)")
        per_run.append({int(r["frame"]): r for r in rows})
    n = len(per_run)
    lo, hi = chi2_quantile(6 * n, -1.959964) / n, chi2_quantile(6 * n, 1.959964) / n
    print(f"{n} runs; 95 % band of the mean NEES at a frame: [{lo:.3f}, {hi:.3f}]")
    for name, pose, cov in (("measurement", "est_", "meas_cov_"),
                            ("filter", "filt_", "filt_cov_")):
        means = []
        for k in sorted(set.intersection(*(set(r) for r in per_run))):
            v = [nees(r[k], pose, cov) for r in per_run]
            if all(x is not None for x in v):
                means.append(sum(v) / n)
        if not means:
            print(f"{name}: no frame with a value in every run")
            continue
        inside = sum(lo <= m <= hi for m in means) / len(means)
        below = sum(m < lo for m in means) / len(means)
        print(f"{name}: {len(means)} frames, inside {inside:.3f}, below {below:.3f}, above "
              f"{1 - inside - below:.3f}, mean NEES {sum(means) / len(means):.3f} (6 if right)")


if __name__ == "__main__":
    main()
