"""The generalisation verdict: does the shape-dependent policy beat DR on unseen shapes?

The rule (``docs/corpus_policies.md``, fixed before any corpus result), applied to two
``drake_tactile.rl.evaluate`` results of the same pair of policies, one on corpus test
shapes and one on the library objects:

1. ``a`` above ``b`` in mean contact points and in mean coverage on at least
   ``share`` (80%) of the corpus shapes;
2. ``a`` never collapses: on every corpus shape its mean contact points are at least
   half of ``b``'s;
3. on every library object ``a`` is not below ``b`` beyond trial noise: below beyond noise
   means mean(a) + 2 sqrt(se_a^2 + se_b^2) < mean(b), se the standard error over trials.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Verdict:
    """The rule's three parts and the per-row numbers they were judged on."""

    a: str
    b: str
    shapes: list[dict] = field(default_factory=list)
    """Per corpus shape: mean contact points and coverage of ``a`` and ``b``."""
    library: list[dict] = field(default_factory=list)
    """Per library object: means, standard errors and whether ``a`` is below beyond noise."""
    share: float = 0.8
    wins: int = 0
    """Corpus shapes on which ``a`` is above ``b`` in both contact points and coverage."""
    collapses: list[str] = field(default_factory=list)
    """Corpus shapes on which ``a`` has less than half of ``b``'s contact points."""
    below: list[str] = field(default_factory=list)
    """Library objects on which ``a`` is below ``b`` beyond trial noise."""

    @property
    def wins_needed(self) -> int:
        """Corpus shapes ``a`` must be above ``b`` on: ``share`` of them, rounded up."""
        return int(np.ceil(self.share * len(self.shapes)))

    @property
    def passed(self) -> dict[str, bool]:
        """Each part of the rule, by name, and whether it holds."""
        return {
            "above on the corpus": self.wins >= self.wins_needed,
            "never collapses": not self.collapses,
            "not below on the library": not self.below,
        }


def below_beyond_noise(a: "list[float]", b: "list[float]", row: str = "") -> tuple[float, bool]:
    """The trial-noise test of one row: the standard error of mean(a) - mean(b) over the
    trials, and whether mean(a) + 2 se < mean(b) (``a`` below ``b`` beyond noise)."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if min(len(x), len(y)) < 2:
        raise ValueError(f"row {row!r} has {min(len(x), len(y))} trial(s); the noise test needs >= 2")
    se = float(np.sqrt(x.var(ddof=1) / len(x) + y.var(ddof=1) / len(y)))
    return se, bool(x.mean() + 2 * se < y.mean())


def _columns(results: dict, a: str, b: str) -> None:
    for metric in ("contact_points", "coverage"):
        if metric not in results:
            raise ValueError(f"the results have no {metric!r}; they must come from drake_tactile.rl.evaluate")
        for row, cells in results[metric].items():
            missing = [p for p in (a, b) if p not in cells]
            if missing:
                raise ValueError(f"row {row!r} has no column {missing[0]!r}; its columns are {', '.join(cells)}")


def judge(corpus: dict, library: dict, a: str = "sdp_gen", b: str = "dr_gen", share: float = 0.8) -> Verdict:
    """Applies the rule to the evaluation ``corpus`` (corpus test shapes) and ``library``
    (the library objects, at least 2 trials each) of policies ``a`` and ``b``."""
    if not 0 < share <= 1:
        raise ValueError(f"share {share!r} must be in (0, 1]")
    _columns(corpus, a, b)
    _columns(library, a, b)
    verdict = Verdict(a, b, share=share)
    for row, cells in corpus["contact_points"].items():
        cov = corpus["coverage"][row]
        entry = {
            "shape": row,
            f"{a}_points": float(np.mean(cells[a])),
            f"{b}_points": float(np.mean(cells[b])),
            f"{a}_coverage": float(np.mean(cov[a])),
            f"{b}_coverage": float(np.mean(cov[b])),
        }
        entry["win"] = entry[f"{a}_points"] > entry[f"{b}_points"] and entry[f"{a}_coverage"] > entry[f"{b}_coverage"]
        entry["collapse"] = entry[f"{a}_points"] < 0.5 * entry[f"{b}_points"]
        verdict.wins += entry["win"]
        if entry["collapse"]:
            verdict.collapses.append(row)
        verdict.shapes.append(entry)
    for row, cells in library["contact_points"].items():
        se, below = below_beyond_noise(cells[a], cells[b], row)
        verdict.library.append(
            {"object": row, a: float(np.mean(cells[a])), b: float(np.mean(cells[b])), "se": se, "below": below}
        )
        if below:
            verdict.below.append(row)
    return verdict


def verdict_markdown(v: Verdict) -> str:
    """The verdict as Markdown: the three parts, then the per-row tables."""
    lines = [
        f"## {v.a} against {v.b}: the generalisation rule",
        "",
        "| part | result | passed |",
        "|---|---|---|",
        f"| above in contact points and coverage on >= {v.share:.0%} of corpus shapes | "
        f"{v.wins} of {len(v.shapes)} (needed {v.wins_needed}) | {v.passed['above on the corpus']} |",
        f"| never below half of {v.b}'s contact points | {len(v.collapses)} collapses"
        f"{': ' + ', '.join(v.collapses) if v.collapses else ''} | {v.passed['never collapses']} |",
        f"| not below beyond trial noise on a library object | {len(v.below)} below"
        f"{': ' + ', '.join(v.below) if v.below else ''} | {v.passed['not below on the library']} |",
        "",
        f"### Corpus shapes (mean over trials)\n\n| shape | {v.a} points | {v.b} points | {v.a} coverage | "
        f"{v.b} coverage | win |\n|---|---|---|---|---|---|",
    ]
    for s in v.shapes:
        lines.append(
            f"| {s['shape']} | {s[f'{v.a}_points']:.1f} | {s[f'{v.b}_points']:.1f} | {s[f'{v.a}_coverage']:.3f} | "
            f"{s[f'{v.b}_coverage']:.3f} | {'yes' if s['win'] else 'no'}{' (collapse)' if s['collapse'] else ''} |"
        )
    lines += [
        "",
        f"### Library objects\n\n| object | {v.a} | {v.b} | se of the difference | below |",
        "|---|---|---|---|---|",
    ]
    for r in v.library:
        lines.append(
            f"| {r['object']} | {r[v.a]:.1f} | {r[v.b]:.1f} | {r['se']:.1f} | {'yes' if r['below'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def plot_verdict(v: Verdict, path: str | Path) -> Path:
    """Per corpus shape, ``a`` against ``b`` in contact points and in coverage."""
    from drake_tactile.figures import save_figure, subplots

    fig, axes = subplots(1, 2, figsize=(10, 4.6))
    for ax, metric, label in zip(axes, ("points", "coverage"), ("contact points", "coverage")):
        x = np.array([s[f"{v.b}_{metric}"] for s in v.shapes])
        y = np.array([s[f"{v.a}_{metric}"] for s in v.shapes])
        win = np.array([s["win"] for s in v.shapes], bool)
        top = max(float(np.max(np.r_[x, y], initial=0)) * 1.05, 1e-9)
        ax.plot([0, top], [0, top], "k-", lw=0.8, label="equal")
        if metric == "points":
            ax.plot([0, top], [0, top / 2], "k:", lw=0.8, label="half (collapse below)")
        ax.scatter(x[win], y[win], s=18, c="tab:green", label=f"{v.a} wins")
        ax.scatter(x[~win], y[~win], s=18, c="tab:red", label="no win")
        ax.set_xlabel(f"{v.b}, {label}")
        ax.set_ylabel(f"{v.a}, {label}")
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Corpus test shapes: {v.wins} of {len(v.shapes)} won (needed {v.wins_needed})")
    return save_figure(fig, path, dpi=110)


def relative_gaps(v: Verdict) -> np.ndarray:
    """Per corpus shape (``v.shapes``' order): ``a``'s mean contact points over ``b``'s, less
    1, with one point added to each, so that a shape neither touches is a tie, not a loss."""
    a, b = (np.array([e[f"{p}_points"] for e in v.shapes], float) for p in (v.a, v.b))
    return (a + 1) / (b + 1) - 1


def extremes(v: Verdict, n: int = 4) -> tuple[list[int], list[int]]:
    """The rows of ``v.shapes`` where ``a`` does worst against ``b`` (``relative_gaps``,
    lowest first) and best (highest last): ``n`` each, fewer when there are under 2n
    shapes, and no row twice (one shape: it is the worst, and there is no best)."""
    from drake_tactile.figures import ranked_ends

    if not v.shapes:
        raise ValueError("the verdict has no corpus shapes to rank")
    return ranked_ends(relative_gaps(v), n)


def plot_shapes(v: Verdict, shapes, path: str | Path, n: int = 4) -> Path:
    """Per corpus shape, ``a``'s contact points relative to ``b``'s as sorted bars (green
    where ``a`` wins), and below them a gallery of the ``n`` shapes where ``a`` does worst
    against ``b`` and the ``n`` where it does best. ``shapes``: the corpus shapes (``name``
    and ``mesh``), at least those of the verdict's rows."""
    from matplotlib.figure import Figure

    from drake_tactile.figures import save_figure
    from drake_tactile.shapes.gallery import draw_shape

    by_name = {s.name: s for s in shapes}
    missing = [e["shape"] for e in v.shapes if e["shape"] not in by_name]
    if missing:
        raise ValueError(f"no mesh for the verdict's shape(s) {', '.join(missing[:5])}; give the corpus shapes judged")
    gap = relative_gaps(v)
    order = np.argsort(gap, kind="stable")
    worst, best = extremes(v, n)
    ends = worst + best
    k = len(worst)
    fig = Figure(figsize=(max(10, 1.6 * len(ends)), 7.5))
    grid = fig.add_gridspec(2, len(ends), height_ratios=[1.2, 1])
    bars = fig.add_subplot(grid[0, :])
    colours = ["tab:green" if v.shapes[i]["win"] else "tab:red" for i in order]
    bars.bar(np.arange(len(order)), 100 * gap[order], color=colours)
    bars.axhline(0, color="k", lw=0.8)
    bars.axhline(-50, color="k", ls=":", lw=0.8, label="half (collapse below)")
    bars.set_xticks(np.arange(len(order)), [v.shapes[i]["shape"] for i in order], rotation=90, fontsize=6)
    bars.set_xlim(-0.6, len(order) - 0.4)
    bars.set_ylabel(f"{v.a} against {v.b},\ncontact points (%)")
    bars.set_title(f"{v.wins} of {len(v.shapes)} corpus test shapes won (green: above in points and coverage)")
    bars.grid(axis="y", alpha=0.3)
    bars.legend(fontsize=8, loc="upper left")
    for column, i in enumerate(ends):
        e = v.shapes[i]
        ax = fig.add_subplot(grid[1, column], projection="3d")
        side = "worst" if column < k else "best"
        title = f"{side}\n{e['shape']}\n{e[f'{v.a}_points']:.0f} against {e[f'{v.b}_points']:.0f} points"
        draw_shape(ax, by_name[e["shape"]].mesh, title, extent=0.19)
    fig.subplots_adjust(left=0.07, right=0.99, top=0.95, bottom=0.0, hspace=0.45, wspace=0)
    return save_figure(fig, path, dpi=100, tight_layout=False)


def write_verdict(
    corpus: dict,
    library: dict,
    out: str | Path,
    intro: str,
    a: str = "sdp_gen",
    b: str = "dr_gen",
    shapes=None,
):
    """Judges one training seed's pair (``judge``) and writes ``verdict.md`` (under
    ``intro``), ``verdict.json`` and ``verdict.png`` in ``out``, and with ``shapes`` (the
    corpus shapes judged) ``shapes.png`` (``plot_shapes``); returns their paths."""
    import json

    verdict = judge(corpus, library, a, b)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"md": out / "verdict.md", "json": out / "verdict.json", "png": out / "verdict.png"}
    paths["md"].write_text(f"# Generalisation: {a} against {b}\n\n{intro.strip()}\n\n" + verdict_markdown(verdict))
    summary = {
        "passed": verdict.passed,
        "wins": verdict.wins,
        "wins_needed": verdict.wins_needed,
        "collapses": verdict.collapses,
        "below": verdict.below,
    }
    paths["json"].write_text(json.dumps(summary, indent=1) + "\n")
    plot_verdict(verdict, paths["png"])
    if shapes is not None:
        paths["shapes"] = plot_shapes(verdict, shapes, out / "shapes.png")
    return paths


def _policy_means(results: dict, metric: str) -> dict[str, float]:
    """Each policy column's mean over rows of its per-row mean over trials."""
    table = results[metric]
    policies = next(iter(table.values()))
    return {p: float(np.mean([np.mean(cells[p]) for cells in table.values()])) for p in policies}


def _seed_results(out: str | Path) -> dict[int, tuple[dict, dict]]:
    """Training seed -> (corpus results, library results) of every ``out/seedN`` holding
    ``corpus/results.json`` and ``library/results.json``, by seed.

    Raises:
        FileNotFoundError: ``out`` holds no such seed folder.
    """
    import json
    import re

    out = Path(out)
    found = sorted(
        (int(m.group(1)), d)
        for d in (out.iterdir() if out.is_dir() else [])
        if (m := re.fullmatch(r"seed(\d+)", d.name))
        and (d / "corpus" / "results.json").is_file()
        and (d / "library" / "results.json").is_file()
    )
    if not found:
        raise FileNotFoundError(f"{out} holds no seedN/corpus/results.json and seedN/library/results.json")
    return {
        seed: tuple(json.loads((d / part / "results.json").read_text()) for part in ("corpus", "library"))
        for seed, d in found
    }


def between_seeds(out: str | Path, policy: str, share: float = 0.8) -> list[dict]:
    """Two trainings of one recipe judged against each other as the rule judges a pair:
    for every ordered pair of training seeds (i, j) of ``out`` (``seed_summary``'s
    folders), over the corpus shapes both were evaluated on (a pair with none is left
    out), on how many of them seed j's ``policy`` is above seed i's in mean
    contact points and in mean coverage (``wins``), and ``advantage_needed``: seed j's
    points and coverage multiplied by any factor above 1 + ``advantage_needed`` on every
    shape would make ``share`` of the shapes wins (negative where seed j has that many
    already). It is the rule's count with no shape input in play: how far apart one
    recipe's seeds fall shape by shape. One point and 0.001 of coverage (0.1 percentage
    point) are added to both sides before the factor is taken, so that a shape neither
    touches is a tie, as in ``relative_gaps``.

    Raises:
        FileNotFoundError: ``out`` holds no seed folder.
        ValueError: ``share`` outside (0, 1]; a seed's corpus results have no ``policy``
            column or no shapes.
    """
    if not 0 < share <= 1:
        raise ValueError(f"share = {share!r} must be in (0, 1]")
    corpora = {seed: corpus for seed, (corpus, _) in _seed_results(out).items()}
    means = {}  # seed -> shape -> (points, coverage), padded
    for seed, corpus in corpora.items():
        _columns(corpus, policy, policy)
        rows = list(corpus["contact_points"])
        if not rows:
            raise ValueError(f"seed {seed}'s corpus results have no shapes")
        if sorted(corpus["coverage"]) != sorted(rows):
            raise ValueError(f"seed {seed}'s corpus results have other shapes in coverage than in contact points")
        means[seed] = {
            s: (np.mean(corpus["contact_points"][s][policy]) + 1.0, np.mean(corpus["coverage"][s][policy]) + 1e-3)
            for s in rows
        }
    pairs = []
    for i in corpora:
        for j in corpora:
            shapes = [s for s in means[i] if s in means[j]]
            if i == j or not shapes:
                continue
            (pi, ci), (pj, cj) = (np.array([means[k][s] for s in shapes]).T for k in (i, j))
            needed = int(np.ceil(share * len(shapes)))
            factor = np.sort(np.maximum(pi / pj, ci / cj))  # per shape, what j needs to win
            pairs.append(
                {
                    "policy": policy,
                    "seeds": [i, j],
                    "wins": int(np.sum((pj > pi) & (cj > ci))),
                    "shapes": len(shapes),
                    "wins_needed": needed,
                    "advantage_needed": float(factor[needed - 1] - 1),
                }
            )
    return pairs


def seed_summary(
    out: str | Path, a: str = "sdp_gen", b: str = "dr_gen", reference: str | None = None
) -> dict[str, dict]:
    """The rule over training seeds: for every ``out/seedN`` holding ``corpus/results.json``
    and ``library/results.json`` (as ``reproduce corpus-policies`` writes them), the
    verdict's parts, each policy's mean contact points and coverage on both sets, ``a``'s
    mean contact points on the corpus shapes less ``b``'s, and with ``reference`` (a column
    of the corpus results) the number of corpus shapes on which ``b`` has more mean contact
    points than ``reference``.

    Raises:
        FileNotFoundError: ``out`` holds no such seed folder.
    """
    summary = {}
    for seed, (corpus, library) in _seed_results(out).items():
        v = judge(corpus, library, a, b)
        points = _policy_means(corpus, "contact_points")
        summary[f"seed {seed}"] = {
            "passed": v.passed,
            "holds": all(v.passed.values()),
            "wins": v.wins,
            "shapes": len(v.shapes),
            "wins_needed": v.wins_needed,
            "collapses": len(v.collapses),
            "below": v.below,
            "corpus_points": points,
            "corpus_coverage": _policy_means(corpus, "coverage"),
            "library_points": _policy_means(library, "contact_points"),
            "points_difference": points[a] - points[b],
        }
        if reference is not None:
            _columns(corpus, b, reference)
            summary[f"seed {seed}"]["above_reference"] = sum(
                float(np.mean(cells[b])) > float(np.mean(cells[reference]))
                for cells in corpus["contact_points"].values()
            )
    return summary


def write_seed_summary(
    out: str | Path,
    a: str = "sdp_gen",
    b: str = "dr_gen",
    command: str = "drake-tactile reproduce corpus-policies",
    reference: str | None = None,
) -> dict[str, Path]:
    """``seed_summary`` of ``out`` as ``verdict.md`` (a row per training seed, linking each
    seed's own verdict, ``a`` − ``b`` mean points and, with ``reference``, the shapes where
    ``b`` has more points than it; written by ``command``) with a sentence on the seeds
    where the rule holds and those where ``a`` has fewer points, ``verdict.json``
    (``holds_in``, ``fewer_points_in``, ``seeds``, ``between_seeds``) and ``verdict.png`` (each policy's mean
    contact points and coverage on the corpus shapes, per seed) in ``out``; returns their
    paths. With two seeds or more it adds ``between_seeds`` of ``a`` and of ``b`` (a
    section of ``verdict.md``; ``between_seeds`` in ``verdict.json``, empty with one seed).

    Raises:
        FileNotFoundError: ``out`` holds no seed folder.
        ValueError: a seed's results lack a column."""
    import json

    from drake_tactile.figures import save_figure, subplots

    summary = seed_summary(out, a, b, reference)
    out = Path(out)
    policies = list(next(iter(summary.values()))["corpus_points"])
    holds = sum(s["holds"] for s in summary.values())
    fewer = sum(s["points_difference"] < 0 for s in summary.values())
    extra = [f"{a} − {b} points"] + ([f"shapes {b} > {reference} in points"] if reference is not None else [])
    lines = [
        f"# Generalisation over training seeds: {a} against {b}",
        "",
        f"Written by `{command}`; the rule is in docs/corpus_policies.md, each seed's tables and verdict in `seedN/`.",
        "",
        f"**The rule holds in {holds} of {len(summary)} training seeds.**",
        "",
        "| seed | rule holds | wins (needed) | collapses | below on the library | "
        + " | ".join(f"{p} points" for p in policies)
        + " | "
        + " | ".join(f"{p} coverage" for p in policies)
        + " | "
        + " | ".join(f"{p} library points" for p in policies)
        + " | "
        + " | ".join(extra)
        + " |",
        "|---" * (5 + 3 * len(policies) + len(extra)) + "|",
    ]
    for label, s in summary.items():
        seed_dir = label.replace(" ", "")
        lines.append(
            f"| [{label}]({seed_dir}/verdict.md) | {'yes' if s['holds'] else 'no'} | {s['wins']} of {s['shapes']} "
            f"({s['wins_needed']}) | {s['collapses']} | {', '.join(s['below']) or 'none'} | "
            + " | ".join(f"{s['corpus_points'][p]:.1f}" for p in policies)
            + " | "
            + " | ".join(f"{s['corpus_coverage'][p]:.1%}" for p in policies)
            + " | "
            + " | ".join(f"{s['library_points'][p]:.1f}" for p in policies)
            + f" | {s['points_difference']:+.1f}"
            + (f" | {s['above_reference']} of {s['shapes']}" if reference is not None else "")
            + " |"
        )
    lines.append("")
    lines.append("Points and coverage: mean per episode over the corpus test shapes (library: over the objects).")
    lines.append("")
    lines.append(f"{a} has fewer mean contact points than {b} on the corpus shapes in {fewer} of {len(summary)} seeds.")
    spread = [row for p in (a, b) for row in between_seeds(out, p)] if len(summary) > 1 else []
    if spread:
        lines += [
            "",
            "## Two trainings of one recipe, judged as the rule judges a pair",
            "",
            "Seed j's policy against seed i's of the same recipe: the shapes where it is above in "
            "both measures, and the uniform advantage in both that it would have needed on every "
            "shape to reach the rule's count. No shape input differs between them, so this is "
            "how far apart one recipe's trainings fall, shape by shape.",
            "",
            "| policy | seed j over seed i | wins (needed) | uniform advantage needed |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {r['policy']} | {r['seeds'][1]} over {r['seeds'][0]} | {r['wins']} of {r['shapes']} "
            f"({r['wins_needed']}) | {r['advantage_needed']:+.1%} |"
            for r in spread
        ]
    paths = {"md": out / "verdict.md", "json": out / "verdict.json", "png": out / "verdict.png"}
    paths["md"].write_text("\n".join(lines) + "\n")
    paths["json"].write_text(
        json.dumps({"holds_in": holds, "fewer_points_in": fewer, "seeds": summary, "between_seeds": spread}, indent=1)
        + "\n"
    )
    fig, axes = subplots(1, 2, figsize=(9, 3.8))
    width = 0.8 / len(policies)
    for ax, key, label in zip(axes, ("corpus_points", "corpus_coverage"), ("contact points", "coverage")):
        for k, p in enumerate(policies):
            x = np.arange(len(summary)) - 0.4 + width * (k + 0.5)
            ax.bar(x, [s[key][p] for s in summary.values()], width, label=p)
        ax.set_xticks(range(len(summary)), list(summary))
        ax.set_ylabel(f"mean {label} per episode")
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Corpus test shapes per training seed: the rule holds in {holds} of {len(summary)}")
    save_figure(fig, paths["png"], dpi=110)
    return paths
