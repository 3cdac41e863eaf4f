"""Seed-level statistics of evaluations repeated over training seeds.

A policy's Table III cell over one seed is the mean of that seed's trials; over several
seeds, the unit of replication is the seed, not the trial: trials of one seed share one
trained policy, so they say how noisy one policy's episodes are, not how much the recipe's
outcome varies. Per object and policy, ``seed_statistics`` gives the mean over seeds of
the per-seed means with a 95% confidence interval from Student's t with n_seeds - 1
degrees of freedom, and, for a pair of policies A and B (default SDP and DR):

* per seed, A − B with Welch's test over that seed's trials
  (``drake_tactile.rl.evaluate.compare_policies``): is the difference beyond trial noise
  for this one trained pair;
* over seeds, the paired t-test of the per-seed means (``scipy.stats.ttest_rel``; A and
  B of one seed share the evaluation's trial seeds): is the difference beyond seed noise,
  which is what a claim about the recipe needs.

With two seeds the paired test has one degree of freedom and its interval is wide; that
is what two seeds can say. ``write_seed_stats`` writes the Markdown table, the numbers as
JSON and a per-seed plot; ``drake-tactile seed-stats`` runs it on ``results.json`` files
(e.g. the committed seed 0 and seed 1 Table III results, ``docs/sweeps.md``).
``seed_table`` and ``plot_seed_differences`` are the per-seed view of ``reproduce seeds``:
each seed's A − B with Welch's p over its trials, side by side.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from drake_tactile.rl.evaluate import compare_policies


def _interval(values: "list[float]") -> tuple[float, float]:
    """The t-based 95% interval of the mean of ``values`` (nan, nan with fewer than two
    or without spread)."""
    from scipy import stats

    x = np.asarray(values, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return (math.nan, math.nan) if len(x) < 2 else (float(x[0]), float(x[0]))
    low, high = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
    return float(low), float(high)


def seed_statistics(
    by_seed: dict[str, dict],
    a: str | None = "sdp",
    b: str | None = "dr",
    metric: str = "contact_points",
    alpha: float = 0.05,
) -> dict:
    """The seed-level statistics of ``by_seed`` (seed label -> ``evaluate`` results whose
    columns are named alike in every seed, e.g. "sdp" and "dr").

    Returns ``{"metric", "seeds": [labels], "objects", "policies", "alpha",
    "means": {obj: {policy: {"per_seed", "mean", "std", "ci95"}}},
    "difference": {obj: {"per_seed", "welch": [{difference, ci95, p_value} per seed],
    "mean", "ci95", "p_paired", "seeds_above", "seeds_below"}}}`` (``difference`` only
    when ``a`` and ``b`` are given). ``ci95`` is (nan, nan) with one seed and
    ``p_paired`` nan below two seeds or when every seed has the same difference.
    Objects are those every seed evaluated.

    Raises:
        ValueError: no seeds, a seed without ``metric``, or a policy ``a``/``b`` missing.
    """
    from scipy import stats

    if not by_seed:
        raise ValueError("seed statistics need the results of at least one seed")
    tables = {}
    for label, results in by_seed.items():
        if metric not in results:
            raise ValueError(f"{label}: metric {metric!r} is not in the results; they hold {', '.join(results)}")
        tables[label] = results[metric]
    first = next(iter(tables.values()))
    objects = [o for o in first if all(o in t for t in tables.values())]
    if not objects:
        raise ValueError("the seeds' results have no object in common")
    policies = [p for p in first[objects[0]] if all(p in t[o] for t in tables.values() for o in objects)]
    for p in (a, b):
        if p is not None and p not in policies:
            raise ValueError(
                f"policy {p!r} is not in every seed's results; the policies all seeds hold are "
                f"{', '.join(policies) or 'none'}"
            )
    policies = [p for p in (a, b) if p is not None] + [p for p in policies if p not in (a, b)]
    means = {}
    for obj in objects:
        means[obj] = {}
        for p in policies:
            per_seed = [float(np.mean(t[obj][p])) for t in tables.values()]
            means[obj][p] = {
                "per_seed": per_seed,
                "mean": float(np.mean(per_seed)),
                "std": float(np.std(per_seed, ddof=1)) if len(per_seed) > 1 else math.nan,
                "ci95": _interval(per_seed),
            }
    out = {
        "metric": metric,
        "seeds": list(by_seed),
        "objects": objects,
        "policies": policies,
        "alpha": alpha,
        "a": a,
        "b": b,
        "means": means,
    }
    if a is None or b is None:
        return out
    welch = {label: compare_policies(results, a, b, metric) for label, results in by_seed.items()}
    out["difference"] = {}
    for obj in objects:
        xa, xb = np.array(means[obj][a]["per_seed"]), np.array(means[obj][b]["per_seed"])
        d = xa - xb
        within = [welch[label].get(obj) for label in by_seed]
        p_paired = math.nan
        if len(d) >= 2 and np.ptp(d) > 0:
            p_paired = float(stats.ttest_rel(xa, xb).pvalue)
        out["difference"][obj] = {
            "per_seed": d.tolist(),
            "welch": within,
            "mean": float(d.mean()),
            "ci95": _interval(d.tolist()),
            "p_paired": p_paired,
            "seeds_above": sum(w is not None and w["difference"] > 0 and w["p_value"] < alpha for w in within),
            "seeds_below": sum(w is not None and w["difference"] < 0 and w["p_value"] < alpha for w in within),
        }
    return out


def _num(x: float, digits: int = 0, sign: bool = False) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    return f"{x:{'+' if sign else ''}.{digits}f}"


def seed_stats_markdown(stats: dict) -> str:
    """The Markdown tables of ``seed_statistics``: each policy's mean over seeds with its
    seed-level 95% interval and the per-seed means; then A − B per object: each seed's
    difference with Welch's p over its trials, the mean over seeds, its t interval and
    the paired test over seeds, and a one-line count."""
    n = len(stats["seeds"])
    digits = 3 if stats["metric"] == "coverage" else 0
    metric = stats["metric"].replace("_", " ")
    lines = [
        f"### {metric}: mean over {n} seeds [95% interval over seeds]; per-seed means in parentheses",
        "",
        "| object | " + " | ".join(stats["policies"]) + " |",
        "|---" * (len(stats["policies"]) + 1) + "|",
    ]
    for obj in stats["objects"]:
        cells = []
        for p in stats["policies"]:
            m = stats["means"][obj][p]
            per_seed = ", ".join(_num(v, digits) for v in m["per_seed"])
            cells.append(
                f"{_num(m['mean'], digits)} [{_num(m['ci95'][0], digits)}, {_num(m['ci95'][1], digits)}] ({per_seed})"
            )
        lines.append(f"| {obj} | " + " | ".join(cells) + " |")
    lines.append("")
    if "difference" not in stats:
        return "\n".join(lines)
    A, B, alpha = stats["a"].upper(), stats["b"].upper(), stats["alpha"]
    lines += [
        f"### {A} − {B}, {metric}: per seed (Welch's p over its trials), and over seeds (paired t-test, "
        f"{n} seeds, {max(n - 1, 0)} degree{'s' * (n != 2)} of freedom)",
        "",
        "| object | "
        + " | ".join(f"{s} (p)" for s in stats["seeds"])
        + f" | mean over seeds | 95% interval over seeds | paired p | seeds {A} > {B} / {A} < {B} "
        f"(Welch p < {alpha}) |",
        "|---" * (n + 5) + "|",
    ]
    above_mean = above_paired = below_paired = 0
    for obj in stats["objects"]:
        d = stats["difference"][obj]
        cells = [(_num(w["difference"], digits, True) + f" ({w['p_value']:.3f})") if w else "–" for w in d["welch"]]
        lines.append(
            f"| {obj} | " + " | ".join(cells) + f" | {_num(d['mean'], digits, True)} | "
            f"[{_num(d['ci95'][0], digits, True)}, {_num(d['ci95'][1], digits, True)}] | "
            f"{_num(d['p_paired'], 3)} | {d['seeds_above']} / {d['seeds_below']} |"
        )
        above_mean += d["mean"] > 0
        beyond = math.isfinite(d["p_paired"]) and d["p_paired"] < alpha
        above_paired += beyond and d["mean"] > 0
        below_paired += beyond and d["mean"] < 0
    lines += [
        "",
        f"{A} is above {B} on {above_mean} of {len(stats['objects'])} objects on the mean over {n} seeds; "
        f"beyond seed noise (paired p < {alpha}) above on {above_paired} and below on {below_paired}.",
        "",
    ]
    return "\n".join(lines)


def plot_per_seed(stats: dict, out: str | Path) -> Path:
    """The PNG ``out``: left, each policy's per-seed means (one marker per seed) and their
    mean with the seed-level 95% interval, per object; right (with a pair), each seed's
    A − B with Welch's interval over its trials, and the mean over seeds with the t
    interval over seeds."""
    from drake_tactile.figures import save_figure, subplots

    objects, policies, seeds = stats["objects"], stats["policies"], stats["seeds"]
    markers = "osD^v<>phX*"
    panels = 2 if "difference" in stats else 1
    fig, axes = subplots(1, panels, figsize=(panels * (1.5 + 0.9 * len(objects)), 4), squeeze=False)
    ax = axes[0][0]
    width = 0.8 / len(policies)
    for j, p in enumerate(policies):
        x = np.arange(len(objects)) - 0.4 + width * (j + 0.5)
        color = f"C{j}"
        for k, label in enumerate(seeds):
            y = [stats["means"][o][p]["per_seed"][k] for o in objects]
            ax.plot(
                x,
                y,
                markers[k % len(markers)],
                color=color,
                alpha=0.5,
                ms=5,
                label=f"{p}, {label}" if len(policies) * len(seeds) <= 12 else None,
            )
        mean = np.array([stats["means"][o][p]["mean"] for o in objects])
        ci = np.array([stats["means"][o][p]["ci95"] for o in objects], float)
        err = np.nan_to_num(np.abs(np.stack([mean - ci[:, 0], ci[:, 1] - mean])))
        ax.errorbar(x, mean, yerr=err, fmt="_", color=color, ms=14, capsize=3, lw=1.5)
    ax.set_xticks(range(len(objects)), objects, rotation=30)
    ax.set_ylabel(stats["metric"].replace("_", " "))
    ax.set_title(f"per seed (markers) and mean over {len(seeds)} seeds, 95% interval", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    if panels == 2:
        ax = axes[0][1]
        width = 0.8 / (len(seeds) + 1)
        for k, label in enumerate(seeds):
            x = np.arange(len(objects)) - 0.4 + width * (k + 0.5)
            welch = [stats["difference"][o]["welch"][k] for o in objects]
            d = np.array([w["difference"] if w else np.nan for w in welch])
            err = np.array(
                [[w["difference"] - w["ci95"][0], w["ci95"][1] - w["difference"]] if w else [0, 0] for w in welch]
            ).T
            ax.errorbar(x, d, yerr=err, fmt=markers[k % len(markers)], capsize=2, alpha=0.7, label=label)
        x = np.arange(len(objects)) + 0.4 - width / 2
        d = np.array([stats["difference"][o]["mean"] for o in objects])
        ci = np.array([stats["difference"][o]["ci95"] for o in objects], float)
        err = np.nan_to_num(np.abs(np.stack([d - ci[:, 0], ci[:, 1] - d])))
        ax.errorbar(x, d, yerr=err, fmt="s", color="black", capsize=3, label="mean over seeds")
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_xticks(range(len(objects)), objects, rotation=30)
        A, B = stats["a"].upper(), stats["b"].upper()
        ax.set_ylabel(f"{A} − {B}")
        ax.set_title(f"{A} − {B}: per seed (Welch 95%) and over seeds (t 95%)", fontsize=10)
        ax.legend(fontsize=7)
    return save_figure(fig, out, dpi=100)


def write_seed_stats(
    by_seed: dict[str, dict],
    out_dir: str | Path,
    a: str | None = "sdp",
    b: str | None = "dr",
    metric: str = "contact_points",
    title: str = "Seed statistics",
    intro: str = "",
) -> dict[str, Path]:
    """``seed_stats.md`` (``seed_stats_markdown`` under ``title`` and ``intro``),
    ``seed_stats.json`` (``seed_statistics``) and ``per_seed.png`` (``plot_per_seed``)
    in ``out_dir``; returns their paths."""
    stats = seed_statistics(by_seed, a, b, metric)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"md": out_dir / "seed_stats.md", "json": out_dir / "seed_stats.json", "png": out_dir / "per_seed.png"}
    paths["md"].write_text(f"# {title}\n\n" + (intro.strip() + "\n\n" if intro else "") + seed_stats_markdown(stats))
    paths["json"].write_text(json.dumps(stats, indent=1, allow_nan=True) + "\n")
    plot_per_seed(stats, paths["png"])
    return paths


def load_seed_results(specs: "list[str]") -> dict[str, dict]:
    """``{label: results}`` from ``LABEL=PATH`` items, PATH an ``evaluate`` results.json
    (or a folder holding one); a policy column may be renamed with ``LABEL=PATH:OLD=NEW``
    (several, comma-separated), e.g. ``seed1=models/x/results.json:sdp_seed1=sdp``."""
    out = {}
    for spec in specs:
        label, sep, rest = spec.partition("=")
        if not sep or not label or not rest:
            raise ValueError(f"seed results {spec!r}: give LABEL=PATH[:OLD=NEW,...], e.g. seed0=docs/results/table3")
        path_text, _, renames = rest.partition(":")
        path = Path(path_text)
        path = path / "results.json" if path.is_dir() else path
        if not path.is_file():
            raise FileNotFoundError(f"seed results {spec!r}: {path} does not exist")
        try:
            results = json.loads(path.read_text())
            results["contact_points"]
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{path} is not an evaluate results.json ({e!r})") from None
        names = {}
        for item in filter(None, renames.split(",")):
            old, eq, new = item.partition("=")
            if not eq or not old or not new:
                raise ValueError(f"seed results {spec!r}: bad column rename {item!r}; give OLD=NEW")
            names[old] = new
        if label in out:
            raise ValueError(f"seed label {label!r} is given twice")
        out[label] = rename_columns(results, names)
    return out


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
    from drake_tactile.figures import save_figure, subplots

    comparisons, _, objects = _comparisons(seeds, a, b, metric)
    A, B = a.upper(), b.upper()
    fig, ax = subplots(figsize=(1.2 + 0.8 * len(objects), 3.6))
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
    return save_figure(fig, out, dpi=100)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the ``seed-stats`` subcommand to the CLI."""
    p = subparsers.add_parser(
        "seed-stats",
        help="seed-level statistics of Table III results over training seeds (mean, 95%% CI, paired test)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "results",
        nargs="+",
        metavar="LABEL=PATH[:OLD=NEW]",
        help="each seed's results.json (or its folder), e.g. 'seed 0=docs/results/table3'",
    )
    p.add_argument("--a", default="sdp", help="policy A of the difference A − B (default sdp)")
    p.add_argument("--b", default="dr", help="policy B (default dr)")
    p.add_argument("--metric", default="contact_points", help="the metric (default contact_points)")
    p.add_argument("--out", required=True, help="folder for seed_stats.md, seed_stats.json, per_seed.png")
    p.add_argument("--title", default="Seed statistics", help="the Markdown's title")
    p.set_defaults(func=cmd_seed_stats)


def cmd_seed_stats(args: argparse.Namespace) -> int:
    """``seed-stats``: writes the tables and the plot, prints the Markdown."""
    by_seed = load_seed_results(args.results)
    command = "drake-tactile seed-stats " + " ".join(f"'{r}'" if " " in r else r for r in args.results)
    command += f" --a {args.a} --b {args.b} --metric {args.metric} --out {args.out}"
    command += f" --title '{args.title}'" if args.title != "Seed statistics" else ""
    paths = write_seed_stats(
        by_seed, args.out, args.a, args.b, args.metric, args.title, intro=f"Written by `{command}`."
    )
    print(paths["md"].read_text())
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0
