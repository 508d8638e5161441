"""Batch runs on Dask: equal to single runs, scheduler-independent, resumable, loss-free."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
from distributed import LocalCluster

from sim2d import load_world, simulate
from sim2d.experiments.batch import run_batch
from sim2d.experiments.compare import paired
from sim2d.world.loading import WorldError
from tests.conftest import FAULTY

pytestmark = pytest.mark.slow  # every test here starts a Dask cluster

WORLD = "consensus_random_66"
SET = ["run.duration=15"]  # 30 periods: most runs reach consensus
GRID = {"controller.rule": ["jadbabaie", "vicsek"]}
SEEDS = list(range(20))


def table(path) -> list[dict]:
    rows = pq.read_table(path / "results.parquet").to_pylist()
    for r in rows:  # how long a run took, and how many runs shared that time, are not results
        r.pop("wall_time"), r.pop("chunk_runs")
    return rows


@pytest.fixture(scope="module")
def local_default(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    return out, run_batch(WORLD, SEEDS, GRID, out, SET, workers=2)


def test_every_cell_and_seed_is_a_row_equal_to_a_single_run(local_default):
    out, rows = local_default
    assert len(rows) == 40 and all(r["status"] == "ok" for r in rows)
    for row in rows[::7]:
        alone = simulate(load_world(WORLD, [*SET, f"controller.rule={row['grid.controller.rule']}",
                                            f"run.seed={row['seed']}"]))
        for key, value in alone.metrics.items():
            assert row[key] == value, key
    assert [(r["grid.controller.rule"], r["seed"]) for r in rows] == [
        (rule, s) for rule in GRID["controller.rule"] for s in SEEDS]
    summary = json.loads((out / "summary.json").read_text())
    assert [c["runs"] for c in summary["cells"]] == [20, 20]
    against = summary["cells"][1]["against_first_cell"]["iterations_to_consensus"]
    vicsek, linear = ([r["iterations_to_consensus"] for r in rows if r["grid.controller.rule"] == rule]
                      for rule in GRID["controller.rule"][::-1])
    assert against == paired(vicsek, linear) and "wilcoxon_p" in against


def test_batch_figures_are_box_plots_per_cell(local_default, tmp_path):
    from PIL import Image

    from sim2d.cli import main

    out, _ = local_default
    assert main(["figures", str(out), "--out", str(tmp_path), "--width", "600",
                 "--height", "400"]) == 0
    written = sorted(p.name for p in tmp_path.glob("*.png"))
    assert "batch_iterations_round4.png" in written
    assert Image.open(tmp_path / "batch_iterations_round4.png").size == (600, 400)


def test_an_explicit_local_cluster_gives_the_identical_table(local_default, tmp_path):
    out, _ = local_default
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        run_batch(WORLD, SEEDS, GRID, tmp_path, SET, client=cluster.scheduler_address)
    assert table(tmp_path) == table(out)


def test_chunks_of_any_size_give_the_table_of_one_run_at_a_time(local_default, tmp_path):
    out, _ = local_default  # automatic chunks: 3 seeds each
    run_batch(WORLD, SEEDS, GRID, tmp_path, SET, workers=2, chunk=1)
    assert table(tmp_path) == table(out)


def test_a_physical_batch_in_chunks_gives_the_table_of_one_run_at_a_time(tmp_path):
    world = ["robots.model=diff_drive", "run.duration=25"]
    seeds = list(range(6))
    run_batch("sweep_line", seeds, {"controller.weights": ["uniform", "boundary"]}, tmp_path / "one",
              world, workers=2, chunk=1)
    rows = run_batch("sweep_line", seeds, {"controller.weights": ["uniform", "boundary"]}, tmp_path / "four",
                     world, workers=2, chunk=4)
    assert table(tmp_path / "four") == table(tmp_path / "one")
    assert [r["chunk_runs"] for r in rows] == [4, 4, 4, 4, 2, 2] * 2  # wall_time: a share of its chunk's
    assert len({r["wall_time"] for r in rows[:4]}) == 1


def test_a_chunk_with_a_seed_that_cannot_start_runs_its_seeds_one_at_a_time(tmp_path):
    rows = run_batch(WORLD, list(range(10)), None, tmp_path,
                     [*SET, "controller.name=faulty:FailsForSomeSeeds"], workers=2, plugins=[FAULTY],
                     chunk=5)
    alone = run_batch(WORLD, list(range(10)), None, tmp_path / "alone",
                      [*SET, "controller.name=faulty:FailsForSomeSeeds"], workers=2, plugins=[FAULTY],
                      chunk=1)
    assert table(tmp_path) == table(tmp_path / "alone")
    assert 0 < sum(r["status"] == "ok" for r in rows) == sum(r["status"] == "ok" for r in alone) < 10


def test_runs_that_raise_are_error_rows_and_the_batch_goes_on(tmp_path):
    rows = run_batch(WORLD, list(range(10)), None, tmp_path,
                     [*SET, "controller.name=faulty:FailsForSomeSeeds"], workers=2, plugins=[FAULTY])
    errors = [r for r in rows if r["status"] != "ok"]
    assert 0 < len(errors) < 10
    assert all("this seed fails on purpose" in r["status"] for r in errors)


def test_a_killed_batch_resumes_without_losing_or_redoing_rows(tmp_path):
    command = [sys.executable, "-m", "sim2d.cli", "batch", WORLD, "--seeds", "0:40",
               "--set", "run.duration=20", "--out", str(tmp_path), "--workers", "1", "--quiet"]
    proc = subprocess.Popen(command, start_new_session=True)  # its own group: workers die with it
    log = tmp_path / "rows.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not log.exists() or
                                           len(log.read_text().splitlines()) < 5):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = [json.loads(line)["key"] for line in log.read_text().splitlines() if line.strip()]
    assert 5 <= len(before) < 40
    assert subprocess.run(command).returncode == 0
    after = [json.loads(line)["key"] for line in log.read_text().splitlines() if line.strip()]
    assert len(after) == len(set(after)) == 40  # none lost, none run twice
    assert after[: len(before)] == before
    assert len(pq.read_table(tmp_path / "results.parquet")) == 40


def test_a_bad_grid_value_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(WorldError, match=r"^--grid robots.speed=nan: robots.speed: Input should be a finite"):
        run_batch(WORLD, [0, 1], {"robots.speed": [float("nan"), 0.002]}, tmp_path, SET, workers=1)
    assert not (tmp_path / "rows.jsonl").exists()


def test_kept_run_folders_stay_inside_out_and_failures_keep_their_cause(tmp_path):
    grid = {"description": ["/../../escaped", "plain"], "controller.name": ["faulty:FailsForSomeSeeds"]}
    rows = run_batch(WORLD, list(range(6)), grid, tmp_path / "b", SET, workers=1, keep_trajectories=True,
                     plugins=[FAULTY])
    kept = sorted(p.name for p in (tmp_path / "b" / "runs").iterdir())
    assert not (tmp_path / "escaped").exists() and all("/" not in k and ".." not in k for k in kept)
    failed = [r for r in rows if r["status"] != "ok"]
    assert failed and all(r["status"] == "RuntimeError: this seed fails on purpose" for r in failed)
    assert len(kept) == len(rows) - len(failed)  # a run that could not start leaves no folder
    for folder in (tmp_path / "b" / "runs").iterdir():
        assert {p.name for p in folder.iterdir()} == {"summary.json", "trajectory.npz"}


def test_a_batch_beside_another_cluster_says_nothing_of_ports(tmp_path):
    """Dask warns in four lines when its HTTP port is taken (two batches at once); sim2d stays quiet."""
    import socket

    holder = socket.socket()
    try:
        holder.bind(("", 8787))  # held here, or already held by another cluster: taken either way
        holder.listen()
    except OSError:
        pass
    try:
        done = subprocess.run([sys.executable, "-m", "sim2d.cli", "batch", WORLD, "--seeds", "0:2",
                               "--set", "run.duration=2", "--out", str(tmp_path), "--workers", "1",
                               "--quiet"], capture_output=True, text=True)
    finally:
        holder.close()
    assert done.returncode == 0, done.stderr
    assert "already in use" not in done.stderr


def test_a_folder_of_another_world_is_refused_in_one_line_and_fresh_starts_it_again(tmp_path, capsys):
    from sim2d.cli import main

    out = str(tmp_path / "b")
    common = ["--seeds", "0:2", "--set", "run.duration=5", "--workers", "1", "--quiet", "--out", out]
    assert main(["batch", "sweep_line", *common]) == 0
    capsys.readouterr()
    assert main(["batch", "barrier_landmarks", *common]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds a batch of 'sweep_line'" in err and "--fresh" in err
    assert main(["batch", "barrier_landmarks", *common, "--fresh"]) == 0
    said = capsys.readouterr().out.splitlines()
    assert said[1].startswith("  (world as is): 2 runs; periods_to_form reached in ")
    assert "converged" not in "".join(said)  # each cell says once how many reached what
    rows = pq.read_table(tmp_path / "b" / "results.parquet").to_pylist()
    assert len(rows) == 2 and "formation_error" in rows[0]  # barrier_landmarks' own rows, and only them


def test_an_edited_world_file_is_not_answered_with_the_old_rows(tmp_path, capsys):
    from sim2d.cli import main
    from sim2d.world.loading import resolve_world

    world = tmp_path / "mine.toml"
    world.write_text(resolve_world("consensus_complete_12").read_text())
    common = ["--seeds", "0:2", "--workers", "1", "--quiet", "--out", str(tmp_path / "b")]
    assert main(["batch", str(world), *common]) == 0
    world.write_text(world.read_text().replace("seed = 0", "seed = 0\nframe_period = 0.5"))
    capsys.readouterr()
    assert main(["batch", str(world), *common]) == 2
    assert "made from another world or another version of it" in capsys.readouterr().err


def test_a_second_batch_in_a_folder_in_use_is_refused(tmp_path, capsys):
    import fcntl

    from sim2d.cli import main

    out = tmp_path / "b"
    out.mkdir()
    with (out / ".lock").open("w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # as a running batch holds it
        assert main(["batch", "consensus_complete_12", "--seeds", "0:2", "--quiet", "--out", str(out)]) == 2
    assert "another batch is running in this folder" in capsys.readouterr().err
    assert not (out / "rows.jsonl").exists()


def test_rows_are_keyed_by_the_resolved_world_not_by_how_it_was_typed(tmp_path):
    """The same grid value typed two ways is one run; a changed world is another."""
    first = run_batch(WORLD, [0, 1], {"robots.speed": [0.002]}, tmp_path, SET, workers=1)
    again = run_batch(WORLD, [0, 1], {"robots.speed": [2e-3]}, tmp_path, SET, workers=1)
    assert [r["key"] for r in first] == [r["key"] for r in again]
    other = run_batch(WORLD, [0, 1], {"robots.speed": [0.003]}, tmp_path, SET, workers=1)
    assert not {r["key"] for r in other} & {r["key"] for r in first}
