"""Ripple against estimation noise, the crossover (docs/studies.md), from Python: where the
gain run's noise-driven deviation from the ideal noise-free run reaches each mode's ripple.
    PYTHONPATH=build/python /usr/bin/python3 examples/python/crossover.py [OUT.png]
writes docs/figures/2026-12-22-python-crossover.png: noise.yaml as it is (64 runs, 30-40 s on 2
cores), (10, 10, 180) on its +1 branch (first_turn). A quicker look, 2 of the 4 seeds, by a
dotted override of the study: pulsevs.sweep(path, jobs=2, **{"grid.seeds": [1, 2]})."""
import os
import sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pulsevs

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
r = pulsevs.sweep(os.path.join(root, "assets/studies/noise.yaml"), jobs=2)
fig, axes = plt.subplots(1, 2, figsize=(13, 4.5), layout="tight")
for ax, phi_z in zip(axes, np.unique(r["phi_z_deg"])):
    case = (r["phi_z_deg"] == phi_z) & (r["first_turn"] == 1)
    gain = case & (r["mode"] == "gain")
    sigmas = np.unique(r["noise_sigma"][gain])
    dev = np.array([r["epsilon_table_vs_ideal"][gain & (r["noise_sigma"] == s)].mean()
                    for s in sigmas])
    ax.plot(sigmas, dev, "k-o", ms=4, label="gain vs ideal (noise-driven deviation)")
    for i, m in enumerate(["pwm", "pfm"]):
        ripple = r["epsilon_table"][case & (r["mode"] == m) & (r["noise_sigma"] == 0)].mean()
        ax.axhline(ripple, color=f"C{i}", ls="--", label=f"{m} ripple (σ = 0)")
        k = np.argmax(dev >= ripple)  # the first σ at or above the ripple (0: none)
        if k > 0:  # σ*, interpolated in log ε
            s = np.interp(np.log(ripple), np.log(dev[k - 1:k + 1]), sigmas[k - 1:k + 1])
            ax.axvline(s, color=f"C{i}", ls=":", label=f"σ* {m} = {s:.3g}")
            print(f"case (10, 10, {phi_z:g}) {m}: sigma* = {s:.3g}")
    ax.set(yscale="log", xlabel="image noise σ (gray levels)", ylabel="ε (table convention)",
           title=f"case (10, 10, {phi_z:g})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
fig.suptitle(f"pulsevs.sweep of noise.yaml: {r.nrows} rows in {r.report['wall_s']:.0f} s")
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else
            os.path.join(root, "docs/figures/2026-12-22-python-crossover.png"), dpi=100)
