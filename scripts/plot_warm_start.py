"""results/matched_280k/collapse.png: contact points per training episode and SAC's
entropy coefficient of the two runs warm-started from the committed actors with new
critics (their episodes.csv and progress.csv, copied into results/matched_280k/).

    .venv/bin/python scripts/plot_warm_start.py
"""
import csv, sys
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
for v, color in (("sdp", "C0"), ("dr", "C1")):
    rows = list(csv.DictReader(open(f"results/matched_280k/{v}/episodes.csv")))
    t = np.array([float(r["timesteps"]) for r in rows]); c = np.array([float(r["contact_points"]) for r in rows])
    axes[0].plot(t, c, ".", color=color, alpha=0.5, label=f"{v}: episode")
    k = 10
    axes[0].plot(t[k-1:], np.convolve(c, np.ones(k)/k, "valid"), "-", color=color, label=f"{v}: mean of {k}")
    p = [r for r in csv.DictReader(open(f"results/matched_280k/{v}/progress.csv")) if r.get("train/ent_coef")]
    axes[1].semilogy([float(r["time/total_timesteps"]) for r in p], [float(r["train/ent_coef"]) for r in p], color=color, label=f"{v}: entropy coefficient")
for ax in axes:
    ax.axvline(231000, color="gray", ls=":"); ax.axvline(241000, color="k", ls="--")
    ax.set_xlabel("env steps"); ax.legend(fontsize=8)
axes[0].set_ylabel("contact points per training episode")
axes[1].set_ylabel("SAC entropy coefficient")
fig.suptitle("Warm start from the committed actors with new critics: updates from 231,000 (dotted), actor held until 241,000 (dashed)")
fig.tight_layout(); fig.savefig("results/matched_280k/collapse.png", dpi=100)
