#!/usr/bin/python3
"""Plots the feature points' image paths of `pulsevs run` folders, one panel per folder.

Usage: /usr/bin/python3 tools/plot_image_paths.py RUN_DIR [RUN_DIR ...] --out FILE.png
           [--modes gain,pwm,pfm] [--label TEXT ...] [--camera NAME_OR_FILE] [--margin-px M]
           [--title TEXT]

The paper's Figure 4 panels in pixels, with and without a visibility constraint: for each
RUN_DIR every feature point's true image path over the run (trace_<mode>.csv: its x<i>, y<i>
columns, the normalized image coordinates of the true pose; a trace without them is projected
from its pose columns tx..rz and summary.json's target_points_T and desired_depth_m), drawn
through the camera's pinhole intrinsics over the image rectangle [-1/2, W - 1/2] x
[-1/2, H - 1/2] (pixel centres at integers; a lens camera's distortion is not applied). The
start of each path is a dot, the goal (the points seen from the desired pose) a cross; the
margin the features keep from the border is dashed where the summary or the run's scenario
gives control.visibility_margin_px (or --margin-px). Each panel is labelled with the run's
strategy (control.visibility, from summary.json or the scenario file; the folder's name when
neither says; --label, once per RUN_DIR in order, overrides), and, per mode, the least distance
of any feature point (centre) to the border (px, < 0: outside), the run's own min_border_px of
the features' outlines where the summary has it (the margin applies to those), and the run's
status.

The camera: --camera, else summary.json's vision camera (a name under assets/cameras or a YAML
path), else its visibility camera, else default-640x480. One PNG is written, atomically.
Headless (Agg backend); uses Debian's python3-matplotlib, python3-numpy and python3-yaml.
Exit status 2 on a usage or input error, with one line naming the file.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

COLORS = {"gain": "k", "pwm": "tab:red", "pfm": "tab:blue", "pfm-grid": "tab:green"}
ASSETS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "assets")


class InputProblem(Exception):
    pass


def find_key(node, key):
    """The first value of `key` anywhere in a JSON tree (depth first), or None."""
    if isinstance(node, dict):
        if key in node:
            return node[key]
        for v in node.values():
            found = find_key(v, key)
            if found is not None:
                return found
    elif isinstance(node, list):
        for v in node:
            found = find_key(v, key)
            if found is not None:
                return found
    return None


def load_yaml(path):
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise InputProblem(f"{path}: {e}") from e


def scenario_control(summary, run_dir):
    """The control section of the run's scenario file, or {} when it cannot be read."""
    path = summary.get("inputs", {}).get("scenario_file", "")
    for p in (path, os.path.join(os.path.dirname(os.path.abspath(run_dir)), path)):
        if p and os.path.isfile(p):
            try:
                doc = load_yaml(p)
            except InputProblem:
                return {}
            c = doc.get("control") if isinstance(doc, dict) else None
            return c if isinstance(c, dict) else {}
    return {}


def visibility_of(summary, run_dir):
    """(strategy or None, margin_px or None) from summary.json, else the scenario file."""
    strategy = find_key(summary, "visibility")  # the modes' "visibility" when a strategy ran
    margin = find_key(summary, "visibility_margin_px")
    if isinstance(strategy, dict):  # {"strategy": ..., "margin_px": ...}
        margin = strategy.get("margin_px", margin)
        strategy = strategy.get("strategy")
    control = scenario_control(summary, run_dir)
    if strategy is None:
        strategy = control.get("visibility")
    if margin is None:
        margin = control.get("visibility_margin_px")
    if strategy is None and control:
        strategy = "none"  # the key's default
    return strategy, (float(margin) if margin is not None else None)


def camera_path(name):
    if "/" in name or name.endswith((".yaml", ".yml")):
        return name
    return os.path.join(ASSETS, "cameras", name + ".yaml")


def load_camera(name):
    path = camera_path(name)
    doc = load_yaml(path)
    try:
        k = [float(v) for v in doc["camera_matrix"]["data"]]
        return {"name": name, "width": int(doc["image_width"]), "height": int(doc["image_height"]),
                "fx": k[0], "cx": k[2], "fy": k[4], "cy": k[5]}
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise InputProblem(f"{path}: not a camera file (image_width, image_height, "
                           f"camera_matrix.data): {e}") from e


def camera_of(summary, override):
    if override:
        return load_camera(override)
    inputs = summary.get("inputs", {})
    name = (inputs.get("vision") or {}).get("camera") or find_key(inputs, "visibility_camera")
    return load_camera(name or "default-640x480")


def rotation(tu):
    th = np.linalg.norm(tu)
    if th < 1e-15:
        return np.eye(3)
    k = tu / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


def points_cs(summary):
    """The feature points in the desired camera C* (X_C*T = (I, (0, 0, D)))."""
    inputs = summary.get("inputs", {})
    try:
        p_t = np.array(inputs["target_points_T"], dtype=float).reshape(-1, 3)
        depth = float(inputs["desired_depth_m"])
    except (KeyError, TypeError, ValueError) as e:
        raise InputProblem(f"summary.json: no target_points_T / desired_depth_m: {e}") from e
    return p_t + np.array([0.0, 0.0, depth])


def normalized_paths(trace, p_cs):
    """(rows, points, 2) normalized image coordinates of the true pose's features."""
    names = trace.dtype.names
    n = len(p_cs)
    if all(f"x{i}" in names and f"y{i}" in names for i in range(n)):
        return np.stack([np.column_stack([trace[f"x{i}"], trace[f"y{i}"]]) for i in range(n)], 1)
    out = np.empty((trace.size, n, 2))
    for r in range(trace.size):  # p_C = R_C*Cᵀ (p_C* − t)
        rot = rotation(np.array([trace["rx"][r], trace["ry"][r], trace["rz"][r]]))
        t = np.array([trace["tx"][r], trace["ty"][r], trace["tz"][r]])
        p_c = (p_cs - t) @ rot
        out[r] = p_c[:, :2] / p_c[:, 2:3]
    return out


def to_pixels(xy, cam):
    return np.stack([cam["fx"] * xy[..., 0] + cam["cx"], cam["fy"] * xy[..., 1] + cam["cy"]], -1)


def border_distance(uv, cam):
    """The least distance (px) of any point to the image border over the run (< 0: outside)."""
    w, h = cam["width"], cam["height"]
    d = np.minimum.reduce([uv[..., 0] + 0.5, w - 0.5 - uv[..., 0], uv[..., 1] + 0.5,
                           h - 0.5 - uv[..., 1]])
    return float(np.nanmin(d))


def load_run(run_dir, modes, camera_override):
    summary_path = os.path.join(run_dir, "summary.json")
    try:
        with open(summary_path, encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        raise InputProblem(f"{summary_path}: {e}") from e
    cam = camera_of(summary, camera_override)
    p_cs = points_cs(summary)
    paths = {}
    for m in modes:
        p = os.path.join(run_dir, f"trace_{m}.csv")
        if not os.path.isfile(p):
            continue
        trace = np.genfromtxt(p, delimiter=",", names=True)
        if trace.size == 0 or trace.dtype.names is None or "tx" not in trace.dtype.names:
            raise InputProblem(f"{p}: no trace rows")
        paths[m] = to_pixels(normalized_paths(np.atleast_1d(trace), p_cs), cam)
    if not paths:
        raise InputProblem(f"{run_dir}: no trace_<mode>.csv for modes {','.join(modes)}")
    strategy, margin = visibility_of(summary, run_dir)
    goal = to_pixels(p_cs[:, :2] / p_cs[:, 2:3], cam)
    return {"summary": summary, "camera": cam, "paths": paths, "strategy": strategy,
            "margin": margin, "goal": goal}


def draw_frame(ax, cam, margin):
    w, h = cam["width"], cam["height"]
    ax.add_patch(plt.Rectangle((-0.5, -0.5), w, h, fill=False, color="k", lw=1.2))
    if margin is not None and 0 < 2 * margin < min(w, h):
        ax.add_patch(plt.Rectangle((margin - 0.5, margin - 0.5), w - 2 * margin, h - 2 * margin,
                                   fill=False, color="0.4", lw=0.9, ls="--"))


def limits(runs):
    """Axis limits shared by every panel: the images and the paths (at most one image size
    beyond the border), padded."""
    xs, ys = [], []
    for run in runs:
        w, h = run["camera"]["width"], run["camera"]["height"]
        for uv in run["paths"].values():
            u, v = np.clip(uv[..., 0], -w, 2 * w), np.clip(uv[..., 1], -h, 2 * h)
            xs += [np.nanmin(u), np.nanmax(u)]
            ys += [np.nanmin(v), np.nanmax(v)]
        xs += [-0.5, w - 0.5]
        ys += [-0.5, h - 0.5]
    pad = 0.04 * max(max(xs) - min(xs), max(ys) - min(ys))
    return (min(xs) - pad, max(xs) + pad), (max(ys) + pad, min(ys) - pad)  # y down


def mode_line(run, m, uv):
    info = (run["summary"].get("modes") or {}).get(m) or {}
    text = f"{m}: centres ≥ {border_distance(uv, run['camera']):.0f} px from the border"
    if "min_border_px" in info:  # the run's own measure, of the discs' outlines
        text += f" (outlines {info['min_border_px']:.0f})"
    if "status" in info:
        text += f", {info['status']}"
    if "frames" in info and "frames_invalid" in info:
        text += f", {info['frames_invalid']}/{info['frames']} frames invalid"
    return text


def draw_panel(ax, run, label, lims):
    cam, margin = run["camera"], run["margin"]
    draw_frame(ax, cam, margin)
    lines = []
    for m, uv in run["paths"].items():
        color = COLORS.get(m)
        for j in range(uv.shape[1]):
            ax.plot(uv[:, j, 0], uv[:, j, 1], color=color, lw=0.9, label=m if j == 0 else None)
        ax.plot(uv[0, :, 0], uv[0, :, 1], "o", color=color, ms=4, mfc="none")
        lines.append(mode_line(run, m, uv))
    ax.plot(run["goal"][:, 0], run["goal"][:, 1], "k+", ms=10, mew=1.5, label="goal")
    ax.plot([], [], "o", color="0.3", ms=4, mfc="none", label="start")
    ax.set_xlim(*lims[0])
    ax.set_ylim(*lims[1])
    ax.set_aspect("equal")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    margin_text = f", margin {margin:g} px" if margin is not None else ""
    ax.set_title(f"{label}{margin_text}\n" + "\n".join(lines), fontsize=8)
    ax.legend(fontsize=7, loc="best")


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--out", required=True, help="the PNG to write")
    p.add_argument("--modes", default="gain,pwm,pfm", help="modes to draw, if in the folder")
    p.add_argument("--label", action="append", default=[], dest="labels",
                   help="a panel's label; give it once per RUN_DIR, in order")
    p.add_argument("--camera", default="", help="camera name or YAML file (overrides summary)")
    p.add_argument("--margin-px", type=float, default=None, help="margin to draw (overrides)")
    p.add_argument("--title", default="", help="figure title")
    a = p.parse_args(argv)
    a.modes = [m for m in a.modes.split(",") if m]
    if a.labels and len(a.labels) != len(a.run_dirs):
        p.error(f"--label: {len(a.labels)} labels for {len(a.run_dirs)} folders")
    if not a.out.endswith(".png"):
        p.error(f"--out {a.out}: expected a .png file")
    return a


def save(fig, out):
    d = os.path.dirname(os.path.abspath(out))
    tmp = os.path.join(d, "." + os.path.basename(out) + ".tmp.png")
    fig.tight_layout()
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, out)


def main(argv):
    a = parse_args(argv[1:])
    try:
        runs = [load_run(d, a.modes, a.camera) for d in a.run_dirs]
    except InputProblem as e:
        print(f"plot_image_paths: {e}", file=sys.stderr)
        return 2
    for run in runs:
        if a.margin_px is not None:
            run["margin"] = a.margin_px
    n = len(runs)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.6 * cols, 4.9 * rows), squeeze=False)
    lims = limits(runs)
    for i, (run, d) in enumerate(zip(runs, a.run_dirs)):
        label = a.labels[i] if a.labels else (run["strategy"] or os.path.basename(
            os.path.normpath(d)))
        draw_panel(axes[i // cols][i % cols], run, label, lims)
    for i in range(n, rows * cols):
        axes[i // cols][i % cols].axis("off")
    if a.title:
        fig.suptitle(a.title, fontsize=10)
    save(fig, a.out)
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
