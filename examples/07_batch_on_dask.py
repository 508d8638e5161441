"""07 A batch on Dask: a grid of weightings x seeds on a local cluster, rows as they arrive, resumable."""

from _short import SHORT, periods

from sim2d.experiments.batch import run_batch

if __name__ == "__main__":  # Dask starts worker processes: keep the batch under this guard
    rows = run_batch("consensus_two_cliques", seeds=list(range(4 if SHORT else 50)),
                     grid={"controller.weights": ["uniform", "cosine"]}, out="renders/example_07",
                     overrides=[periods(250, 100), "diagnostics.weight_matrices=false"], workers=2)
    for weights in ("uniform", "cosine"):
        done = [r["iterations_to_consensus"] for r in rows if r["grid.controller.weights"] == weights]
        print(weights, "iterations to consensus:", done)
    print("table: renders/example_07/results.parquet; run it again and finished rows are skipped")
