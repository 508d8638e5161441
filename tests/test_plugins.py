"""A world file or a run folder is data: names resolve only to shipped, installed or user-named classes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sim2d import check_controller, check_model, load_world, simulate
from sim2d.cli import main
from sim2d.robots import MODELS
from sim2d.sim.checks import PluginCheckError
from sim2d.world.loading import WorldError

SIM2D = str(Path(sys.executable).with_name("sim2d"))
SMALL = ["run.duration=10"]
CENTROID = '''
import numpy as np
from sim2d.types import Command


class Centroid:
    """Each robot heads for the centre of itself and its neighbours, at 0.05 m/s."""

    message = ("position",)

    def reset(self, n, rng):
        """No state."""

    def step(self, p):
        """Toward the mean position of the robot and its neighbours."""
        g = p.neighbours
        counts = np.diff(g.indptr) + 1.0
        rows = np.repeat(np.arange(p.n), np.diff(g.indptr))
        centre = p.position.copy()
        np.add.at(centre, rows, p.position[g.indices])
        step = centre / counts[:, None] - p.position
        return Command(speed=np.full(p.n, 0.05), heading=np.arctan2(step[:, 1], step[:, 0]))


class NoReset:
    message = ()

    def step(self, p):
        return Command(speed=np.zeros(p.n), heading=np.zeros(p.n))


class Dice(Centroid):
    """Not deterministic: draws from the global generator."""

    def step(self, p):
        return Command(speed=np.full(p.n, 0.05), heading=np.random.uniform(0, 6, p.n))


class BrokenReset(Centroid):
    def reset(self, n, rng):
        raise RuntimeError("no calibration file")


class BrokenInit(Centroid):
    def __init__(self):
        raise RuntimeError("no port /dev/ttyUSB0")


class Shapeless(Centroid):
    def step(self, p):
        return Command(speed=np.zeros(p.n + 1), heading=np.zeros(p.n + 1))
'''


@pytest.fixture
def mylaw(tmp_path) -> Path:
    """A plugin file somewhere that is not on any import path."""
    path = tmp_path / "somewhere" / "mylaw.py"
    path.parent.mkdir()
    path.write_text(CENTROID)
    return path


def clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


@pytest.mark.parametrize("name", ["subprocess:Popen", "os:system", "this:X", "sim2d.cli:main"])
def test_a_world_naming_a_module_is_refused_before_any_import(name, tmp_path, capsys):
    marker = tmp_path / "ran"
    code = main(["check", "consensus_random_66", "--set",
                 f"controller={{name = '{name}', args = ['sh', '-c', 'touch {marker}']}}"])
    err = capsys.readouterr().err
    assert code == 2 and not marker.exists()
    assert err.count("\n") == 1
    assert "controller.name" in err and "not a plugin file you named" in err


def test_a_run_folder_naming_such_a_class_renders_without_running_it(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["run", "sweep_line", "--out", str(run), "--quiet", "--no-plot", "--set",
                 "run.duration=20"]) == 0
    marker = tmp_path / "ran"
    summary = json.loads((run / "summary.json").read_text())
    summary["world_config"]["controller"] = {"name": "subprocess:Popen",
                                             "args": ["sh", "-c", f"touch {marker}"]}
    summary["world_config"]["robots"]["model"] = "os:system"
    summary["plugins"] = [str(tmp_path / "evil.py")]
    (tmp_path / "evil.py").write_text(f"open({str(marker)!r}, 'w')\n")
    (run / "summary.json").write_text(json.dumps(summary))
    assert main(["render", str(run), "--out", str(tmp_path / "v.gif"), "--quiet",
                 "--width", "320", "--height", "240"]) == 0
    assert main(["figures", str(run), "--width", "320", "--height", "240"]) == 0
    assert not marker.exists()
    assert "evil" not in "".join(sys.modules)


@pytest.mark.slow
def test_a_plugin_file_named_on_the_command_line_runs_renders_and_draws(mylaw, tmp_path):
    world = tmp_path / "w.toml"
    world.write_text(textwrap.dedent('''
        [run]
        duration = 20.0
        [robots]
        count = 6
        model = "ideal_unicycle"
        comm_range = 3.0
        deploy = { region = [[0, 0], [4, 0], [4, 4], [0, 4]] }
        [controller]
        name = "mylaw:Centroid"
    '''))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = elsewhere / "run"
    env = clean_env()
    run = subprocess.run([SIM2D, "run", str(world), "--plugin", str(mylaw), "--out", str(out), "--quiet"],
                         cwd=elsewhere, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["plugins"] == [str(mylaw)]
    assert summary["metrics"]["heading_spread"] is not None
    for cmd in (["render", str(out), "--out", str(elsewhere / "v.gif"), "--width", "320", "--height", "240"],
                ["figures", str(out), "--width", "320", "--height", "240"]):
        done = subprocess.run([SIM2D, *cmd, "--quiet"] if cmd[0] == "render" else [SIM2D, *cmd],
                              cwd=elsewhere, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    check = subprocess.run([SIM2D, "check", str(world), "--plugin", str(mylaw)], cwd=elsewhere, env=env,
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stderr
    assert "checked controller Centroid" in check.stdout and "deterministic, local within 1 hop" in check.stdout
    without = subprocess.run([SIM2D, "check", str(world)], cwd=elsewhere, env=env,
                             capture_output=True, text=True)
    assert without.returncode == 2 and "--plugin" in without.stderr


@pytest.mark.parametrize(("cls", "message"), [
    ("NoReset", "'mylaw:NoReset' is not a controller: it has no reset"),
])
def test_a_class_without_its_protocol_is_refused_before_it_is_made(mylaw, cls, message, capsys):
    code = main(["check", "consensus_random_66", "--plugin", str(mylaw), "--set", f"controller={{name = 'mylaw:{cls}'}}"])
    assert code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize(("cls", "message"), [
    ("BrokenReset", "the run cannot start: RuntimeError: no calibration file"),
    ("Dice", "Dice is not deterministic: period 0 differs"),
    ("Shapeless", "Shapeless: controller returned speed of shape (67,), expected (66,) at period 0"),
])
def test_the_checker_catches_a_misbehaving_controller(mylaw, cls, message, capsys):
    code = main(["check", "consensus_random_66", "--plugin", str(mylaw), "--set", f"controller={{name = 'mylaw:{cls}'}}"])
    assert code == 1 and message in capsys.readouterr().err


@pytest.mark.parametrize("name", MODELS.names())
def test_the_shipped_models_pass_the_model_checker(name):
    world = load_world("sweep_line", [f"robots.model={name}", "run.frame_period=0.25"])
    assert "deterministic, in lockstep with 2 other worlds as alone" in check_model(MODELS.get(name), world)


def test_a_model_that_declares_lockstep_but_couples_worlds_is_caught():
    class Crowded(MODELS.get("ideal_unicycle")):
        """Slower the more robots it drives: wrong for several worlds at once."""

        def advance(self, command, alive, T, substeps, samples=1):
            slowed = type(command)(command.speed * 6 / len(command.speed), heading=command.heading)
            return super().advance(slowed, alive, T, substeps, samples)

    with pytest.raises(PluginCheckError, match="Crowded declares lockstep, but state 1 of a world"):
        check_model(Crowded, load_world("sweep_line", SMALL))


def test_the_shipped_controllers_pass_the_controller_checker():
    from sim2d.controllers import CONTROLLERS

    for world in ("consensus_random_66", "sweep_line", "barrier_landmarks", "corridor_sweep",
                  "quantized_random_8"):
        w = load_world(world, SMALL)
        cls = CONTROLLERS.get(w.controller.name)
        said = check_controller(cls, w)
        assert "local within" in said
        assert ("once over 3 worlds as alone" in said) == getattr(cls, "lockstep", False)


def test_a_controller_that_declares_lockstep_but_couples_worlds_is_caught():
    from sim2d.controllers import CONTROLLERS

    class Crowded(CONTROLLERS.get("barrier")):
        """Slower the more robots it steers: wrong for several worlds at once."""

        def step(self, perception):
            command = super().step(perception)
            return type(command)(command.speed * 6 / perception.n, heading=command.heading)

    with pytest.raises(PluginCheckError, match="Crowded declares lockstep, but at period 0 its commands "
                                               "for world 0 of 3 differ"):
        check_controller(Crowded, load_world("barrier_landmarks", SMALL))


def test_a_model_with_the_wrong_state_is_caught():
    class Flat(MODELS.get("ideal_unicycle")):
        def state(self):
            s = super().state()
            return type(s)(s.position[:, 0], s.heading, s.speed, s.turn_rate)

    with pytest.raises(PluginCheckError, match=r"Flat: state 0 has position of shape \(6,\)"):
        check_model(Flat, load_world("sweep_line", SMALL))


def test_plugin_files_with_one_stem_each_serve_their_own_world(mylaw, tmp_path):
    world = load_world("consensus_random_66", [*SMALL, "controller={name = 'mylaw:Centroid'}"], [mylaw])
    assert world.plugins == (str(mylaw),)
    other = tmp_path / "mylaw.py"
    other.write_text(CENTROID.replace("0.05", "0.01"))
    slow = load_world("consensus_random_66", [*SMALL, "controller={name = 'mylaw:Centroid'}"], [other])
    assert simulate(world).metrics["max_speed"] == pytest.approx(0.05)  # its own file, not the last one
    assert simulate(slow).metrics["max_speed"] == pytest.approx(0.01)
    with pytest.raises(WorldError, match="two plugin files named 'mylaw'"):
        load_world("consensus_random_66", SMALL, [mylaw, other])
    with pytest.raises(WorldError, match="no such plugin file"):
        load_world("consensus_random_66", SMALL, [tmp_path / "missing.py"])


def test_the_python_api_ignores_the_users_own_files(tmp_path):
    (tmp_path / "controllers.py").write_text("raise RuntimeError('the user file controllers.py ran')\n")
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "__init__.py").write_text("raise RuntimeError('the user folder robots ran')\n")
    (tmp_path / "tasks.py").write_text("raise RuntimeError('the user file tasks.py ran')\n")
    (tmp_path / "sim2d_plugin_mylaw.py").write_text("raise RuntimeError('sim2d_plugin_mylaw.py ran')\n")
    code = ("import sim2d; r = sim2d.simulate(sim2d.load_world('sweep_line', ['run.duration=20'])); "
            "sim2d.write_run(r, 'out'); print(r.status, sim2d.read_trajectory('out').periods)")
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=clean_env(),
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["ok", "20"]


@pytest.mark.slow
def test_an_installed_package_registers_a_controller_by_entry_point(tmp_path):
    site = tmp_path / "site"
    dist = site / "fancylaws-1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fancylaws\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[sim2d.controllers]\nfancy = fancylaws:Centroid\n")
    (site / "fancylaws.py").write_text(CENTROID)
    env = clean_env() | {"PYTHONPATH": str(site)}
    code = ("import sim2d; w = sim2d.load_world('consensus_random_66', "
            "['run.duration=5', 'controller={name = \"fancy\"}']); print(sim2d.simulate(w).status)")
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ok"
    listed = subprocess.run([sys.executable, "-c", "import sim2d; sim2d.load_world('consensus_random_66', "
                             "['controller.name=nothing'])"], env=env, capture_output=True, text=True)
    assert "known: barrier, consensus, corridor, external, forces, formation, lattice, lloyd, quantized, sweep, fancy" \
        in listed.stderr




def test_compare_takes_plugin_files_too(mylaw, tmp_path, capsys):
    code = main(["compare", "consensus_random_66", "--plugin", str(mylaw), "--quiet", "--seeds", "0:2",
                 "--both", "run.duration=5", "--set", "controller={name = 'mylaw:Centroid'}",
                 "--vs", "controller.name=consensus", "--metric", "heading_spread",
                 "--json", str(tmp_path / "c.json")])
    assert code == 0, capsys.readouterr().err
    report = json.loads((tmp_path / "c.json").read_text())
    assert report["a"]["reached"] == report["b"]["reached"] == 2


def test_a_run_whose_controller_fails_to_start_says_so_in_one_line(mylaw, tmp_path, capsys):
    code = main(["run", "consensus_random_66", "--plugin", str(mylaw), "--quiet", "--out", str(tmp_path / "r"),
                 "--set", "controller={name = 'mylaw:BrokenReset'}"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1 and "no calibration file" in err


def test_a_plugin_controller_whose_init_raises_is_one_line_naming_its_file(mylaw, capsys):
    code = main(["check", "consensus_random_66", "--plugin", str(mylaw), "--set",
                 "controller={name = 'mylaw:BrokenInit'}"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"sim2d: {mylaw}: controller: BrokenInit.__init__ raised RuntimeError: no port /dev/ttyUSB0")


@pytest.mark.parametrize("code", ["0", "3", "'bye'"])
def test_a_plugin_that_exits_at_import_is_refused_in_one_line(tmp_path, capsys, code):
    plugin = tmp_path / "quits.py"
    plugin.write_text(f"import sys\nsys.exit({code})\n")
    assert main(["check", "sweep_line", "--plugin", str(plugin)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{plugin}: loading the plugin failed: it called sys.exit({code})" in err


def test_a_plugin_task_whose_init_raises_is_one_line_naming_its_file(tmp_path, capsys):
    plugin = tmp_path / "mytask.py"
    plugin.write_text("from sim2d.tasks import Consensus\n\n\nclass Picky(Consensus):\n"
                      "    def __init__(self, world):\n        raise OSError('no map file')\n")
    assert main(["check", "consensus_complete_12", "--plugin", str(plugin), "--set", "task.kind=mytask:Picky"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{plugin}: task.kind: Picky.__init__ raised OSError: no map file" in err


def test_naming_another_controller_starts_its_table_afresh(mylaw, capsys):
    """consensus_random_66's rule and weights are not mylaw:Centroid's: switching the name drops them;
    keys given after the name are the new law's."""
    assert main(["check", "consensus_random_66", "--plugin", str(mylaw), "--set", "controller.name=mylaw:Centroid"]) == 0
    world = load_world("sweep_line", ["controller.name=lloyd", "controller.gain=0.5"])
    assert world.controller.params == {"gain": 0.5}
    same = load_world("sweep_line", ["controller.weights=boundary", "controller.name=sweep"])
    assert same.controller.params["weights"] == "boundary"  # the same law keeps its table
