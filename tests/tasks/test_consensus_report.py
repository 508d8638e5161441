"""The report's consensus experiments (chapters 5 and 6) against sim2d's measured numbers (docs/consensus.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim2d import list_worlds, load_world, simulate
from sim2d.cli import main
from sim2d.experiments.compare import compare, paired, parse_seeds, summarise

NO_DIAG = "diagnostics.weight_matrices=false"


@pytest.mark.slow
def test_two_cliques_cosine_beats_uniform_by_the_measured_ratio():
    # 250 periods cover every uniform run of seeds 0-199 (the slowest needed 224)
    report = compare("consensus_two_cliques", ["controller.weights=uniform"],
                     ["controller.weights=cosine"], list(range(200)),
                     common=[NO_DIAG, "run.duration=125"])
    assert report["a"]["reached"] == report["b"]["reached"] == 200
    assert report["paired"]["b_wins"] >= 0.95  # measured: 100%
    assert 3.0 <= report["paired"]["median_ratio_a_over_b"] <= 3.9  # measured 3.43; report 140/33


def test_complete_graph_uniform_in_one_step_cosine_in_four_to_nine():
    report = compare("consensus_complete_12", ["controller.weights=uniform"],
                     ["controller.weights=cosine"], list(range(30)),
                     metric="iterations_round4", common=[NO_DIAG])
    assert report["a"]["values"] == [1] * 30
    assert all(4 <= v <= 9 for v in report["b"]["values"])
    assert report["paired"]["a_wins"] == 1.0  # the report's "6 vs 5" is reversed


def test_cosine_as_written_oscillates_on_a_path_and_laziness_fixes_it():
    plain = simulate(load_world("consensus_path_4"))
    phi = plain.trajectory.coordination
    assert plain.metrics["iterations_to_consensus"] is None
    assert np.allclose(phi[-1], phi[-3]) and not np.allclose(phi[-1], phi[-2])  # period 2
    assert plain.metrics["slem_mean_weights"] == pytest.approx(1.0)
    lazy = simulate(load_world("consensus_path_4", ["controller.laziness=0.1"]))
    assert lazy.metrics["iterations_to_consensus"] is not None
    assert lazy.metrics["product_rank_final"] == 1


def test_link_dropout_still_reaches_consensus():
    result = simulate(load_world("criteria_dropout_12"))
    m = result.metrics
    assert m["slem_mean_weights"] < 1
    assert m["product_rank_final"] == 1 and m["first_rank_one"] is not None
    counts = result.trajectory.neighbour_count
    assert counts.std(axis=0).min() > 0  # links come and go


CONSENSUS_METRICS = ("heading_spread", "iterations_to_consensus", "iterations_round4",
                     "final_coordination_mean", "min_separation")
DIAGNOSTIC_METRICS = ("product_rank_final", "product_kappa_final", "product_nu_final",
                      "first_rank_one", "first_kappa_below_1e-6", "slem_mean_weights")


@pytest.mark.parametrize("length", ["short", pytest.param("full", marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", list_worlds())
def test_each_shipped_world_runs_and_reports_its_metrics(name, length):
    world = load_world(name, [] if length == "full" else ["run.duration=" + repr(40 * load_world(name).run.control_period)])
    result = simulate(world)
    assert result.status == "ok"
    for key in CONSENSUS_METRICS:
        assert key in result.metrics
    assert ("headings_settled" in result.metrics) == (world.task.kind == "consensus")  # a formation moves on
    if world.diagnostics.weight_matrices:
        for key in DIAGNOSTIC_METRICS:
            assert key in result.metrics
        assert result.trajectory.product_rank.shape == (world.run.periods,)
        nu, kappa = result.trajectory.product_nu, result.trajectory.product_kappa
        assert (kappa <= nu + 1e-9).all()


@pytest.mark.parametrize("name", ["quantized_ring_4", "quantized_random_8"])
def test_quantized_worlds_command_grid_headings(name):
    result = simulate(load_world(name))
    q = 2 * np.pi / 20
    levels = result.trajectory.command_heading / q
    assert np.array_equal(levels, np.round(levels))
    assert result.metrics["headings_settled"] is True  # seed 0 of both: the floor rule settles


def test_paired_wins_and_summaries():
    got = paired([3, 5, None, None, 4], [4, 5, 2, None, None])
    assert {k: got[k] for k in ("a_wins", "b_wins", "ties", "median_ratio_a_over_b", "pairs_with_ratio",
                                "pairs_both_reached")} == {
        "a_wins": 0.4, "b_wins": 0.2, "ties": 0.4, "median_ratio_a_over_b": 0.875,
        "pairs_with_ratio": 2, "pairs_both_reached": 2}
    assert 0.75 <= got["ratio_ci_low"] <= got["ratio_ci_high"] <= 1.0 and got["seeds_needed"] == 17
    s = summarise([1, 2, 3, None])
    assert (s["runs"], s["reached"], s["median"], s["p5"], s["p95"]) == (4, 3, 2.0, 1.1, 2.9)
    assert parse_seeds("3:6") == [3, 4, 5] and parse_seeds("1,5") == [1, 5]


def test_compare_command_prints_a_table_and_writes_json(tmp_path, capsys):
    out = tmp_path / "c.json"
    code = main(["compare", "consensus_complete_12", "--set", "controller.weights=uniform",
                 "--vs", "controller.weights=cosine", "--both", NO_DIAG, "--seeds", "0:4",
                 "--metric", "iterations_round4", "--json", str(out), "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    assert "consensus_complete_12: iterations_round4 over 4 seeds (0..3)" in text
    assert "controller.weights=uniform" in text and "100.0%" in text
    report = json.loads(out.read_text())
    assert report["seeds"] == [0, 1, 2, 3] and report["a"]["values"] == [1, 1, 1, 1]
    assert main(["compare", "consensus_complete_12", "--metric", "nope", "--seeds", "0:1",
                 "--quiet", "--json", str(out)]) == 2


def test_paired_tests_of_a_comparison():
    from scipy import stats

    from sim2d.experiments.stats import paired_tests

    rng = np.random.default_rng(4)
    b = rng.uniform(50, 60, 30)
    a = 3.0 * b + rng.normal(0, 5, 30)
    got = paired_tests(list(a), list(b))
    assert got["wilcoxon_p"] == pytest.approx(stats.wilcoxon(a - b).pvalue) and got["wilcoxon_p"] < 1e-6
    assert got["ratio_ci_low"] < np.median(a / b) < got["ratio_ci_high"] and got["ratio_ci_high"] - got["ratio_ci_low"] < 0.2
    assert got["seeds_needed"] == 6  # a difference this large: as few pairs as the test can use
    noisy = b + rng.normal(0.5, 5, 30)  # a small shift in much noise needs many seeds
    assert paired_tests(list(noisy), list(b))["seeds_needed"] > 100
    assert paired_tests([1.0, 2.0], [1.0, 2.0]) == {"wilcoxon_p": None, "ratio_ci_low": 1.0,
                                                      "ratio_ci_high": 1.0, "seeds_needed": None}
