"""08 Comparing two laws: paired seeds, win fractions, a Wilcoxon test and a bootstrap interval."""

from _short import SHORT

from sim2d.experiments.compare import compare, table

if __name__ == "__main__":  # compare runs on Dask worker processes, as a batch does: keep it under this guard
    report = compare("consensus_random_66", ["controller.weights=uniform"], ["controller.weights=cosine"],
                     seeds=list(range(6 if SHORT else 100)), metric="iterations_to_consensus")
    print(table(report))
