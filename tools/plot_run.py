#!/usr/bin/python3
"""Plots a `pulsevs run` directory as the four panels of the paper's Figures 4-5.

Usage: /usr/bin/python3 tools/plot_run.py RUN_DIR

Reads RUN_DIR/trace_<mode>.csv and writes, beside them:
  fig_trajectory.png  trajectory of the feature centre p in the normalized image plane
  fig_centre.png      its coordinates px, py over time
  fig_velocity.png    the camera's translational velocities vx, vy, vz over time
  fig_distance.png    the Euclidean distance ||p - p_gain|| to the gain-tuning run
and, when the traces carry estimates (vision loop), fig_estimation.png; when they carry a
robot (q_i, qd_i, qd_cmd_i, tau_i columns):
  fig_joints.png      commanded vs actual joint velocities (the pulses, and what the drives
                      make of them), per mode
  fig_torques.png     joint torques, per mode
  fig_spectrum.png    amplitude spectrum of the camera's own twist (finite differences of
                      the pose over each tick), with 1/(2 T̄) and 1/T̄ marked
Headless (Agg backend); uses Debian's python3-matplotlib and python3-numpy.
"""
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = {"gain": "k", "pwm": "tab:red", "pfm": "tab:blue", "pfm-grid": "tab:green"}


def load(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    if data.size == 0 or "t" not in data.dtype.names:
        raise ValueError(f"{path}: no trace rows")
    return data


def save(fig, run_dir, name):
    out = os.path.join(run_dir, name)
    tmp = os.path.join(run_dir, "." + name + ".tmp.png")
    fig.tight_layout()
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, out)
    return out


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    run_dir = argv[1]
    paths = sorted(glob.glob(os.path.join(run_dir, "trace_*.csv")))
    if not paths:
        print(f"plot_run: {run_dir}: no trace_<mode>.csv files", file=sys.stderr)
        return 2
    traces = {}
    for p in paths:
        mode = os.path.basename(p)[len("trace_"):-len(".csv")]
        try:
            traces[mode] = load(p)
        except (ValueError, OSError) as e:
            print(f"plot_run: {e}", file=sys.stderr)
            return 2
    order = [m for m in ("gain", "pwm", "pfm", "pfm-grid") if m in traces]
    order += [m for m in traces if m not in order]
    written = []

    fig, ax = plt.subplots(figsize=(5.5, 5))
    for m in order:
        d = traces[m]
        ax.plot(d["px"], d["py"], color=COLORS.get(m), lw=1, label=m)
        ax.plot(d["px"][0], d["py"][0], "o", color=COLORS.get(m), ms=4)
    ax.plot(0, 0, "k+", ms=12, label="goal")
    ax.set_xlabel("x (normalized)")
    ax.set_ylabel("y (normalized)")
    ax.invert_yaxis()
    ax.set_title("Centre of the visual features")
    ax.axis("equal")
    ax.legend()
    written.append(save(fig, run_dir, "fig_trajectory.png"))

    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for m in order:
        d = traces[m]
        axes[0].plot(d["t"], d["px"], color=COLORS.get(m), lw=1, label=m)
        axes[1].plot(d["t"], d["py"], color=COLORS.get(m), lw=1, label=m)
    axes[0].set_ylabel("px")
    axes[1].set_ylabel("py")
    axes[1].set_xlabel("t (s)")
    axes[0].legend()
    written.append(save(fig, run_dir, "fig_centre.png"))

    fig, axes = plt.subplots(len(order), 1, figsize=(7, 2.2 * len(order)), sharex=True,
                             squeeze=False)
    for ax, m in zip(axes[:, 0], order):
        d = traces[m]
        for k, c in (("vx", "tab:red"), ("vy", "tab:green"), ("vz", "tab:blue")):
            ax.plot(d["t"], d[k], color=c, lw=0.8, label=k)
        ax.set_ylabel(f"{m}\nv (m/s)")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    written.append(save(fig, run_dir, "fig_velocity.png"))

    if "gain" in traces:
        g = traces["gain"]
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for m in order:
            if m == "gain":
                continue
            d = traces[m]
            n = min(len(d), len(g))
            dist = np.hypot(d["px"][:n] - g["px"][:n], d["py"][:n] - g["py"][:n])
            ax.semilogy(d["t"][:n], np.maximum(dist, 1e-12), color=COLORS.get(m), lw=0.8,
                        label=m)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("||p - p_gain||")
        ax.set_title("Distance to the gain-tuning run (every control tick)")
        ax.legend()
        written.append(save(fig, run_dir, "fig_distance.png"))

    est = [m for m in order if "px_est" in traces[m].dtype.names]
    if est:
        fig, axes = plt.subplots(2, 1, figsize=(7, 6))
        for m in est:
            d = traces[m]
            err = np.hypot(d["px_est"] - d["px"], d["py_est"] - d["py"])
            axes[0].semilogy(d["t"], np.maximum(err, 1e-12), color=COLORS.get(m), lw=0.8,
                             label=m)
            fpath = os.path.join(run_dir, f"frames_{m}.csv")
            if os.path.exists(fpath):
                f = np.genfromtxt(fpath, delimiter=",", names=True, dtype=None,
                                  encoding="utf-8")
                ok = np.isfinite(f["est_tx"])
                et = np.sqrt((f["est_tx"] - f["tx"]) ** 2 + (f["est_ty"] - f["ty"]) ** 2 +
                             (f["est_tz"] - f["tz"]) ** 2) * 1e3
                axes[1].semilogy(f["t"][ok], np.maximum(et[ok], 1e-6), ".", ms=3,
                                 color=COLORS.get(m), label=m)
        axes[0].set_ylabel("||p_est - p_true||")
        axes[0].set_title("Centre from the estimate in force (held for T̄) vs true, every tick")
        axes[0].legend()
        axes[1].set_xlabel("t (s)")
        axes[1].set_ylabel("|t_est - t_true| (mm)")
        axes[1].set_title("Pose estimation error at each frame's capture")
        written.append(save(fig, run_dir, "fig_estimation.png"))

    robot = [m for m in order if "qd_1" in traces[m].dtype.names]
    if robot:
        written += plot_robot(run_dir, traces, robot)

    for w in written:
        print(w)
    return 0


def joint_count(d):
    return sum(1 for n in d.dtype.names if n.startswith("qd_cmd_"))


def camera_twist(d):
    """The camera's own twist per tick from the traced pose of C in C* (tx.., rx..: θu),
    by finite differences: the translation rate and the rotation-vector rate (a first-order
    approximation of the body twist, ample for a spectrum)."""
    dt = np.diff(d["t"])
    v = np.stack([np.diff(d[k]) / dt for k in ("tx", "ty", "tz")])
    w = np.stack([np.diff(d[k]) / dt for k in ("rx", "ry", "rz")])
    return dt, v, w


def plot_robot(run_dir, traces, modes):
    out = []
    n = joint_count(traces[modes[0]])
    cmap = plt.get_cmap("tab10")
    fig, axes = plt.subplots(len(modes), 1, figsize=(8, 2.4 * len(modes)), sharex=True,
                             squeeze=False)
    for ax, m in zip(axes[:, 0], modes):
        d = traces[m]
        for i in range(1, n + 1):
            ax.plot(d["t"], d[f"qd_cmd_{i}"], color=cmap(i - 1), lw=0.6, ls="--")
            ax.plot(d["t"], d[f"qd_{i}"], color=cmap(i - 1), lw=0.9, label=f"joint {i}")
        ax.set_ylabel(f"{m}\nq̇ (rad/s, m/s)")
        ax.set_xlim(0, min(2.0, d["t"][-1]))
    axes[0, 0].set_title("Joint velocities: commanded (dashed) and actual, first 2 s")
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("t (s)")
    out.append(save(fig, run_dir, "fig_joints.png"))

    fig, axes = plt.subplots(len(modes), 1, figsize=(8, 2.4 * len(modes)), sharex=True,
                             squeeze=False)
    for ax, m in zip(axes[:, 0], modes):
        d = traces[m]
        for i in range(1, n + 1):
            ax.plot(d["t"], d[f"tau_{i}"], color=cmap(i - 1), lw=0.7, label=f"joint {i}")
        ax.set_ylabel(f"{m}\nτ (N·m, N)")
    axes[0, 0].set_title("Joint torques")
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("t (s)")
    out.append(save(fig, run_dir, "fig_torques.png"))

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ts = None
    for m in modes:
        dt, v, w = camera_twist(traces[m])
        ts = float(np.median(dt))
        for ax, x in ((axes[0], v), (axes[1], w)):
            x = x - x.mean(axis=1, keepdims=True)
            amp = np.sqrt((np.abs(np.fft.rfft(x, axis=1)) ** 2).sum(axis=0)) * 2 / x.shape[1]
            f = np.fft.rfftfreq(x.shape[1], ts)
            ax.semilogy(f[1:], np.maximum(amp[1:], 1e-12), color=COLORS.get(m), lw=0.7,
                        label=m)
    summary = os.path.join(run_dir, "summary.json")
    tbar = None
    if os.path.exists(summary):
        import json
        with open(summary, encoding="utf-8") as fh:
            tbar = json.load(fh).get("inputs", {}).get("tbar")
    for ax, label in ((axes[0], "|v| amplitude (m/s)"), (axes[1], "|ω| amplitude (rad/s)")):
        if tbar:
            ax.axvline(0.5 / tbar, color="0.5", lw=0.8, ls=":")
            ax.axvline(1.0 / tbar, color="0.5", lw=0.8, ls="--")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    axes[0].set_title("Spectrum of the camera's twist (dotted: 1/(2T̄), dashed: 1/T̄)")
    axes[1].set_xlabel("f (Hz)")
    out.append(save(fig, run_dir, "fig_spectrum.png"))
    return out


if __name__ == "__main__":
    sys.exit(main(sys.argv))
