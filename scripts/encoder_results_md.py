"""Prints the Markdown tables of benchmarks/RESULTS.md (## Encoder) from the result CSVs.

    .venv/bin/python scripts/encoder_results_md.py
"""

from __future__ import annotations

import csv
import json

from encoder_common import RESULTS


def read(name: str) -> list[dict]:
    with open(RESULTS / name) as f:
        return list(csv.DictReader(f))


def table(tag: str) -> str:
    rows = read(f"table_{tag}.csv")
    summ = {r["model"]: r for r in read(f"table_{tag}_summary.csv")}
    cats = list(dict.fromkeys(r["category"] for r in rows))
    models = list(dict.fromkeys(r["model"] for r in rows))
    out = []
    for metric, label, fmt in (("chamfer_x1000", "Chamfer x1000 (lower is better)", "{:.1f}"),
                               ("fscore", "F-score@0.01 x100 (higher is better)", "{:.2f}")):
        scale = 100.0 if metric == "fscore" else 1.0
        out.append(f"{label}, {tag} of training each:\n")
        out.append("| model | " + " | ".join(cats) + " | mean | train s | steps |")
        out.append("|---" * (len(cats) + 4) + "|")
        for m in models:
            vals = {r["category"]: float(r[metric]) * scale for r in rows if r["model"] == m}
            s = summ[m]
            out.append(f"| {m} | " + " | ".join(fmt.format(vals[c]) for c in cats)
                       + f" | **{fmt.format(float(s[metric]) * scale)}** | {s['train_seconds']} | {s['steps']} |")
        out.append("")
    return "\n".join(out)


def bench() -> str:
    b = json.loads((RESULTS / "bench.json").read_text())
    lines = [
        ("`train_seconds` (wall; CPU)", f"{b['train_seconds']} s; {b.get('train_cpu_seconds', 'n/a')} s CPU", "<= 60"),
        ("`inference_ms_1000pts` (median of 300 single calls; p90; mean CPU)",
         f"{b['inference_ms_1000pts']} ms; {b['inference_ms_1000pts_p90']} ms; "
         f"{b.get('inference_cpu_ms_1000pts_mean', 'n/a')} ms CPU", "<= 2"),
        ("`recognition_top1_eighth` (with Hopfield; without)",
         f"{b['recognition_top1_eighth']}; {b['recognition_top1_eighth_no_hopfield']}", ">= 0.9"),
        ("Chamfer x1000, full clouds, 5 training objects (plain GMM; 1.5 sigma trunc.; oracle)",
         f"{b['chamfer_x1000_full']}; {b['chamfer_x1000_full_trunc1p5']}; {b['chamfer_x1000_oracle']}", ""),
        ("F-score@0.01 (plain; 1.5 sigma trunc.; oracle)",
         f"{b['fscore_full']}; {b['fscore_full_trunc1p5']}; {b['fscore_oracle']}", ""),
        ("Chamfer x1000 from 1/8 subsets, Hopfield-completed", f"{b['chamfer_x1000_eighth_hopfield']}", ""),
        ("training: steps, final NLL, NLL change over the last 10 %",
         f"{b['train_steps']}, {b['final_nll']}, {b['nll_change_last_10pct']}", ""),
        ("Hopfield beta (automatic)", f"{b['hopfield_beta']}", ""),
        ("1-min load average at start / end (2 cores)",
         f"{b.get('load_avg_1min_at_start', 'n/a')} / {b.get('load_avg_1min_at_end', 'n/a')}", ""),
    ]
    return "\n".join(f"| {a} | {v} | {t} |" for a, v, t in lines)


if __name__ == "__main__":
    print(bench())
    print()
    for tag in ("60s", "300s"):
        print(table(tag))
