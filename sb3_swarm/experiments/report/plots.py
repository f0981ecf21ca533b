"""Report figures (matplotlib, Agg): learning curves, DR bars, a performance profile (rliable)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sb3_swarm.experiments.report.collect import RunsDir
from sb3_swarm.experiments.report.tables import BASELINES, Stat, Table, seeded_bootstrap
from sb3_swarm.storage.files import atomic_save


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    atomic_save(lambda tmp: fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight"), path)
    plt.close(fig)
    return path


def _figure(n_panels: int):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, n_panels, figsize=(5.5 * n_panels, 4), squeeze=False)
    return fig, axes[0]


def method_colors(runs: RunsDir) -> dict[str, tuple]:
    """One colour per method, the same in every figure: tab20's ten hues, then their light tints."""
    import matplotlib

    cmap = matplotlib.colormaps["tab20"]
    order = [*range(0, 20, 2), *range(1, 20, 2)]
    return {name: cmap(order[k % 20]) for k, name in enumerate([*runs.algorithms(), *BASELINES])}


def learning_curves(runs: RunsDir, path: Path, reps: int) -> Path | None:
    """Validation NATU against timesteps per training scale: IQM over seeds, 95 % CI band
    (rliable), greedy's validation NATU dotted."""
    from rliable import library, metrics

    per_point = lambda x: np.array([metrics.aggregate_iqm(x[:, k]) for k in range(x.shape[1])])
    scales = [s for s in runs.train_scales()
              if any(r.curve is not None and len(r.curve["timesteps"]) for r in runs.runs if r.scale == s)]
    if not scales:
        return None
    colors = method_colors(runs)
    fig, axes = _figure(len(scales))
    for ax, scale in zip(axes, scales):
        for algo in runs.algorithms():
            curves = [r.curve for r in runs.seeds(algo, scale).values()
                      if r.curve is not None and len(r.curve["timesteps"])]
            if not curves:
                continue
            length = min(len(c["natu"]) for c in curves)  # capped runs may have fewer points
            steps = curves[0]["timesteps"][:length]
            with seeded_bootstrap():
                point, interval = library.get_interval_estimates(
                    {algo: np.stack([c["natu"][:length] for c in curves])}, per_point, reps=reps)
            ax.plot(steps, point[algo], label=f"{algo} ({len(curves)} seeds)", color=colors[algo])
            ax.fill_between(steps, interval[algo][0], interval[algo][1], color=colors[algo], alpha=0.2)
            ax.plot(steps, curves[0]["natu_greedy"][:length], ls=":", color="grey")
        ax.set(title=f"{scale} (dotted: greedy)", xlabel="timesteps",
               ylabel="validation NATU (IQM, 95 % CI)")
        ax.legend(fontsize="small")
    return _save(fig, path)


def dr_bars(table: Table, path: Path, scale_column: int, dr_column: int, title: str,
            colors: dict[str, tuple]) -> Path:
    """Grouped bars of a table's DR column per scale, with 95 % CI whiskers of the IQM;
    ``colors`` by method (:func:`method_colors`)."""
    scales = list(dict.fromkeys(row[scale_column] for row in table.rows))
    methods = list(dict.fromkeys(row[scale_column + 1] for row in table.rows
                                 if isinstance(row[dr_column], Stat)))
    fig, axes = _figure(1)
    ax, width = axes[0], 0.8 / max(len(methods), 1)
    for k, method in enumerate(methods):
        stats = {row[scale_column]: row[dr_column] for row in table.rows if row[scale_column + 1] == method
                 and isinstance(row[dr_column], Stat)}
        x = [i + k * width for i, s in enumerate(scales) if s in stats]
        values = [stats[s].iqm for s in scales if s in stats]
        errors = np.array([[stats[s].iqm - stats[s].low, stats[s].high - stats[s].iqm]
                           for s in scales if s in stats]).T
        ax.bar(x, values, width, yerr=errors, label=method, capsize=2, color=colors.get(method))
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(scales))], scales)
    ax.set_ylabel("DR (IQM over seeds, 95 % CI)")
    ax.set_title(title)
    ax.legend(fontsize="small", ncol=2)
    return _save(fig, path)


def performance_profile(runs: RunsDir, path: Path, reps: int) -> Path | None:
    """rliable performance profile of NATU over runs, tasks = the scales every method trained at."""
    from rliable import library, plot_utils

    scales = [s for s in runs.train_scales()
              if all(runs.seeds(a, s) for a in runs.algorithms())]
    if not scales:
        return None
    scores = {}
    for algo in runs.algorithms():
        common = sorted(set.intersection(*(set(runs.seeds(algo, s)) for s in scales)))
        if common:
            scores[algo] = np.array([[np.nanmean(runs.seeds(algo, s)[k].evals[s].natu[algo])
                                      for s in scales] for k in common])
    for method in BASELINES:
        if all(s in runs.heuristics and method in runs.heuristics[s].natu for s in scales):
            scores[method] = np.array([[np.nanmean(runs.heuristics[s].natu[method]) for s in scales]])
    low, high = min(v.min() for v in scores.values()), max(v.max() for v in scores.values())
    taus = np.linspace(min(low, 0.0), max(high, 1.0), 81)
    with seeded_bootstrap():
        profiles, cis = library.create_performance_profile(scores, taus, reps=reps)
    from matplotlib.lines import Line2D

    colors = {method: color for method, color in method_colors(runs).items() if method in profiles}
    fig, axes = _figure(1)
    plot_utils.plot_performance_profiles(profiles, taus, performance_profile_cis=cis, colors=colors,
                                         ax=axes[0], xlabel=r"NATU ($\tau$)", labelsize="medium",
                                         ticklabelsize="small")
    axes[0].legend([Line2D([0], [0], color=c) for c in colors.values()], list(colors), fontsize="small")
    axes[0].set_title(f"Performance profile over {', '.join(scales)}")
    return _save(fig, path)
