"""Policy A − policy B per object over several training seeds (the report's seed table).

Each seed's Table III results (``drake_tactile.rl.evaluate.evaluate``) give, per object,
the difference of A's and B's means with its 95% interval and Welch's p
(``compare_policies``); ``seed_table`` puts the seeds side by side with their mean, and
``plot_seed_differences`` draws them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_tactile.rl.evaluate import compare_policies


def rename_columns(results: dict, names: dict[str, str]) -> dict:
    """``results`` with its policy columns renamed by ``names`` (old -> new), e.g. a seed
    replicate's ``sdp_seed1`` to ``sdp`` so that seeds compare column by column."""
    return {
        metric: {obj: {names.get(p, p): v for p, v in row.items()} for obj, row in table.items()}
        for metric, table in results.items()
    }


def _comparisons(seeds: dict[str, dict], a: str, b: str, metric: str) -> tuple[dict, dict, list[str]]:
    comparisons, means = {}, {}
    for label, results in seeds.items():
        if metric not in results:
            raise ValueError(f"{label}: metric {metric!r} is not in the results; they hold {', '.join(results)}")
        table = results[metric]
        missing = sorted({p for row in table.values() for p in (a, b) if p not in row})
        if missing:
            held = sorted({p for row in table.values() for p in row})
            raise ValueError(f"{label}: no column {', '.join(missing)}; the results hold {', '.join(held)}")
        comparisons[label] = compare_policies(results, a, b, metric)
        means[label] = {o: (np.mean(row[a]), np.mean(row[b])) for o, row in table.items()}
    objects = [o for o in next(iter(comparisons.values())) if all(o in c for c in comparisons.values())]
    if not objects:
        raise ValueError("the seeds' results have no object in common")
    return comparisons, means, objects


def seed_table(
    seeds: dict[str, dict], a: str = "sdp", b: str = "dr", metric: str = "contact_points", alpha: float = 0.05
) -> str:
    """A Markdown table: per object, each seed's A − B (Welch's p), the means over seeds,
    and in how many seeds A is above / below B with p < ``alpha``. ``seeds``: label ->
    ``evaluate`` results holding columns ``a`` and ``b``."""
    if not seeds:
        raise ValueError("seed_table needs the results of at least one seed")
    comparisons, means, objects = _comparisons(seeds, a, b, metric)
    A, B = a.upper(), b.upper()
    lines = [
        "| object | "
        + " | ".join(f"{label}: {A} − {B} (p)" for label in seeds)
        + f" | mean {A} | mean {B} | mean {A} − {B} | seeds {A} > {B} / {A} < {B} (p < {alpha}) |",
        "|---" * (len(seeds) + 5) + "|",
    ]
    for obj in objects:
        cells = [f"{c[obj]['difference']:+.0f} ({c[obj]['p_value']:.3f})" for c in comparisons.values()]
        mean_a = np.mean([m[obj][0] for m in means.values()])
        mean_b = np.mean([m[obj][1] for m in means.values()])
        above = sum(c[obj]["difference"] > 0 and c[obj]["p_value"] < alpha for c in comparisons.values())
        below = sum(c[obj]["difference"] < 0 and c[obj]["p_value"] < alpha for c in comparisons.values())
        lines.append(
            f"| {obj} | " + " | ".join(cells) + f" | {mean_a:.0f} | {mean_b:.0f} | {mean_a - mean_b:+.0f} | "
            f"{above} / {below} |"
        )
    return "\n".join(lines) + "\n"


def plot_seed_differences(
    seeds: dict[str, dict],
    out: str | Path,
    a: str = "sdp",
    b: str = "dr",
    metric: str = "contact_points",
    title: str | None = None,
) -> Path:
    """Draws each seed's A − B per object with its 95% interval into the PNG ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    comparisons, _, objects = _comparisons(seeds, a, b, metric)
    A, B = a.upper(), b.upper()
    fig, ax = plt.subplots(figsize=(1.2 + 0.8 * len(objects), 3.6))
    width = 0.8 / len(seeds)
    for k, (label, c) in enumerate(comparisons.items()):
        x = np.arange(len(objects)) - 0.4 + width * (k + 0.5)
        d = np.array([c[o]["difference"] for o in objects])
        err = np.array([[d[i] - c[o]["ci95"][0], c[o]["ci95"][1] - d[i]] for i, o in enumerate(objects)]).T
        ax.errorbar(x, d, yerr=err, fmt="o", capsize=3, label=label)
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xticks(range(len(objects)), objects)
    ax.set_ylabel(f"{A} − {B}, {metric.replace('_', ' ')}")
    ax.set_title(title or f"{A} − {B} per training seed (difference of means, 95% interval)")
    ax.legend()
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
