"""Consensus and sweep under each [network] link model against i.i.d. dropout of the same mean delivery
rate (docs/algorithms.md, "How links fail"): per row, the model's runs over the seeds, its mean
delivery rate r, then the same seeds with `dropout = 1 - r`, paired seed by seed as `sim2d compare`
pairs them.

    .venv/bin/python docs/radio_models.py [SEEDS]   # 200 by default; both cores

Each row is one `sim2d compare WORLD --set MODEL... --vs network.dropout=1-r --seeds 0:SEEDS
--metric METRIC`.
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from sim2d import load_world
from sim2d.experiments.compare import paired, summarise
from sim2d.sim.simulation import Batch

CHUNK = 25  # seeds in lockstep per job
CONSENSUS = ("consensus_random_66", "iterations_to_consensus")
SWEEP = ("sweep_line", "periods_to_form")
ROWS = [
    (*CONSENSUS, ["network.loss=distance", "network.half_distance=1.12", "network.fade=0.07"]),
    (*CONSENSUS, ["network.loss=gilbert_elliott", "network.good_to_bad=0.05", "network.bad_to_good=0.2"]),
    (*CONSENSUS, ["network.bandwidth=4"]),
    (*CONSENSUS, ["network.bandwidth=4", "network.bandwidth_order=random"]),
    (*SWEEP, ["network.loss=distance", "network.half_distance=1.6", "network.fade=0.1"]),
    (*SWEEP, ["network.loss=gilbert_elliott", "network.good_to_bad=0.05", "network.bad_to_good=0.2"]),
    (*SWEEP, ["network.bandwidth=2"]),
    (*SWEEP, ["network.bandwidth=2", "network.bandwidth_order=random"]),
    ("sweep_obstacle", "periods_to_form", ["network.line_of_sight=true"]),
]


def measure(job: tuple[str, str, tuple[str, ...], tuple[int, ...]]) -> list[tuple[float | None, float]]:
    """(metric, delivery_rate) of each seed of one chunk."""
    name, metric, overrides, seeds = job
    results = Batch(load_world(name, list(overrides)), seeds=list(seeds)).run()
    for seed, r in zip(seeds, results, strict=True):
        if r.status != "ok":
            raise RuntimeError(f"{name} {overrides} seed {seed}: {r.error}")
    return [(r.metrics[metric], r.metrics["delivery_rate"]) for r in results]


def run(pool: ProcessPoolExecutor, configs: list[tuple[str, str, list[str]]], seeds: int
        ) -> list[list[tuple[float | None, float]]]:
    chunks = [tuple(range(s, min(s + CHUNK, seeds))) for s in range(0, seeds, CHUNK)]
    jobs = [(name, metric, tuple(o), c) for name, metric, o in configs for c in chunks]
    done = list(pool.map(measure, jobs))
    return [[row for chunk in done[i * len(chunks):(i + 1) * len(chunks)] for row in chunk]
            for i in range(len(configs))]


def _spread(s: dict) -> str:
    if not s["reached"]:
        return "-"
    return f"{s['median']:.4g} ({s['p5']:.4g}-{s['p95']:.4g})"


def main(seeds: int) -> None:
    with ProcessPoolExecutor(2) as pool:
        models = run(pool, ROWS, seeds)
        rates = [float(np.mean([d for _, d in m])) for m in models]
        iid = [(name, metric, [f"network.dropout={1 - r:.4f}"]) for (name, metric, _), r in zip(ROWS, rates,
                                                                                               strict=True)]
        plain = run(pool, iid, seeds)
    print(f"| world (metric) | model | delivered | i.i.d. dropout | reached, model / i.i.d. | "
          f"model: median (p5-p95) | i.i.d.: median (p5-p95) | model wins / i.i.d. wins | "
          f"median paired ratio (95% CI) | Wilcoxon p |   ({seeds} seeds)")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (name, metric, overrides), (_, _, dropout), m, p in zip(ROWS, iid, models, plain, strict=True):
        a, b = [v for v, _ in m], [v for v, _ in p]
        sa, sb, pair = summarise(a), summarise(b), paired(a, b)
        model = " ".join(o.removeprefix("network.") for o in overrides)
        ratio = pair["median_ratio_a_over_b"]
        ci = ("-" if ratio is None or pair["ratio_ci_low"] is None else
              f"{ratio:.3g} ({pair['ratio_ci_low']:.3g}-{pair['ratio_ci_high']:.3g})")
        wilcoxon = "-" if pair["wilcoxon_p"] is None else f"{pair['wilcoxon_p']:.2g}"
        print(f"| {name} ({metric}) | `{model}` | {np.mean([d for _, d in m]):.3f} | "
              f"{dropout[0].split('=')[1]} ({np.mean([d for _, d in p]):.3f}) | {sa['reached']} / "
              f"{sb['reached']} | {_spread(sa)} | {_spread(sb)} | {100 * pair['a_wins']:.0f} % / "
              f"{100 * pair['b_wins']:.0f} % | {ci} | {wilcoxon} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
