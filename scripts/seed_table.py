#!/usr/bin/env python
"""Policy A − policy B per object over several training seeds: each seed's difference of
means with Welch's p (``compare_policies``) and the mean over seeds, from one
``evaluate`` results.json per seed. Prints a Markdown table and, with ``--png``, draws
each seed's difference with its 95% interval per object.

    .venv/bin/python scripts/seed_table.py "seed 0=results/table3/results.json" \
        "seed 1=results/seeds/seed1_same_230k/results.json" --png results/seeds/sdp_minus_dr_230k.png

A seed is LABEL=results.json or just results.json (labelled by its folder's name).
"""

import argparse
import json
from pathlib import Path

import numpy as np

from drake_tactile.rl.evaluate import compare_policies


def load(spec: str, parser: argparse.ArgumentParser) -> tuple[str, dict]:
    label, _, path = spec.rpartition("=")
    path = Path(path)
    if not path.is_file():
        parser.error(f"{path} does not exist (give LABEL=results.json, an evaluate --out folder's results.json)")
    try:
        results = json.loads(path.read_text())
    except ValueError as e:
        parser.error(f"{path} is not JSON ({e})")
    return label or path.parent.name, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seeds", nargs="+", help="LABEL=results.json or results.json, one per training seed")
    parser.add_argument("--a", default="sdp", help="policy column A (default sdp)")
    parser.add_argument("--b", default="dr", help="policy column B (default dr)")
    parser.add_argument("--metric", default="contact_points")
    parser.add_argument("--alpha", type=float, default=0.05, help="Welch p below which a seed's gap counts")
    parser.add_argument("--png", help="also draw the differences into this PNG")
    parser.add_argument("--title", help="the PNG's title (default: A − B per training seed ...); "
                        "for results.json files that are other runs than seeds")
    args = parser.parse_args()
    seeds = [load(s, parser) for s in args.seeds]
    comparisons, means = [], []
    for label, results in seeds:
        if args.metric not in results:
            parser.error(f"{label}: metric {args.metric!r} is not in the results; they hold {', '.join(results)}")
        table = results[args.metric]
        missing = sorted({p for row in table.values() for p in (args.a, args.b) if p not in row})
        if missing:
            held = sorted({p for row in table.values() for p in row})
            parser.error(f"{label}: no column {', '.join(missing)}; the results hold {', '.join(held)}")
        comparisons.append(compare_policies(results, args.a, args.b, args.metric))
        means.append({o: (np.mean(row[args.a]), np.mean(row[args.b])) for o, row in table.items()})
    objects = [o for o in comparisons[0] if all(o in c for c in comparisons)]
    if not objects:
        parser.error("the seeds' results have no object in common")

    a, b = args.a.upper(), args.b.upper()
    print(f"| object | " + " | ".join(f"{label}: {a} − {b} (p)" for label, _ in seeds)
          + f" | mean {a} | mean {b} | mean {a} − {b} | seeds {a} > {b} / {a} < {b} (p < {args.alpha}) |")  # fmt: skip
    print("|---" * (len(seeds) + 5) + "|")
    for obj in objects:
        cells = [f"{c[obj]['difference']:+.0f} ({c[obj]['p_value']:.3f})" for c in comparisons]
        mean_a = np.mean([m[obj][0] for m in means])
        mean_b = np.mean([m[obj][1] for m in means])
        above = sum(c[obj]["difference"] > 0 and c[obj]["p_value"] < args.alpha for c in comparisons)
        below = sum(c[obj]["difference"] < 0 and c[obj]["p_value"] < args.alpha for c in comparisons)
        print(f"| {obj} | " + " | ".join(cells) + f" | {mean_a:.0f} | {mean_b:.0f} | {mean_a - mean_b:+.0f} | "
              f"{above} / {below} |")  # fmt: skip

    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(1.2 + 0.8 * len(objects), 3.6))
        width = 0.8 / len(seeds)
        for k, ((label, _), c) in enumerate(zip(seeds, comparisons)):
            x = np.arange(len(objects)) - 0.4 + width * (k + 0.5)
            d = np.array([c[o]["difference"] for o in objects])
            err = np.array([[d[i] - c[o]["ci95"][0], c[o]["ci95"][1] - d[i]] for i, o in enumerate(objects)]).T
            ax.errorbar(x, d, yerr=err, fmt="o", capsize=3, label=label)
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_xticks(range(len(objects)), objects)
        ax.set_ylabel(f"{a} − {b}, {args.metric.replace('_', ' ')}")
        ax.set_title(args.title or f"{a} − {b} per training seed (difference of means, 95% interval)")
        ax.legend()
        fig.tight_layout()
        Path(args.png).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.png, dpi=100)
        plt.close(fig)


if __name__ == "__main__":
    main()
