"""results/matched_280k/collapse.png: contact points per training episode and SAC's
entropy coefficient of the two runs warm-started from the committed actors with new
critics (their episodes.csv and progress.csv, copied into results/matched_280k/).

    .venv/bin/python scripts/plot_warm_start.py
"""

import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

RESULTS = "results/matched_280k"
UPDATES_FROM, ACTOR_RELEASED = 231000, 241000
WINDOW = 10

fig, axes = plt.subplots(1, 2, figsize=(12, 4))
for variant, color in (("sdp", "C0"), ("dr", "C1")):
    with open(f"{RESULTS}/{variant}/episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    steps = np.array([float(r["timesteps"]) for r in rows])
    points = np.array([float(r["contact_points"]) for r in rows])
    axes[0].plot(steps, points, ".", color=color, alpha=0.5, label=f"{variant}: episode")
    running = np.convolve(points, np.ones(WINDOW) / WINDOW, "valid")
    axes[0].plot(steps[WINDOW - 1 :], running, "-", color=color, label=f"{variant}: mean of {WINDOW}")
    with open(f"{RESULTS}/{variant}/progress.csv", newline="") as f:
        logged = [r for r in csv.DictReader(f) if r.get("train/ent_coef")]
    axes[1].semilogy([float(r["time/total_timesteps"]) for r in logged], [float(r["train/ent_coef"]) for r in logged],
                     color=color, label=f"{variant}: entropy coefficient")  # fmt: skip
for ax in axes:
    ax.axvline(UPDATES_FROM, color="gray", ls=":")
    ax.axvline(ACTOR_RELEASED, color="k", ls="--")
    ax.set_xlabel("env steps")
    ax.legend(fontsize=8)
axes[0].set_ylabel("contact points per training episode")
axes[1].set_ylabel("SAC entropy coefficient")
fig.suptitle("Warm start from the committed actors with new critics: updates from 231,000 (dotted), "
             "actor held until 241,000 (dashed)")  # fmt: skip
fig.tight_layout()
fig.savefig(f"{RESULTS}/collapse.png", dpi=100)
