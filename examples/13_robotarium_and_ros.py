"""13 From sim2d to the Robotarium and ROS: a world's law exported as a Robotarium experiment, run on
sim2d's physics with its one import changed, and the run written as ROS 2 messages (MCAP)."""

import os
import runpy
from pathlib import Path

from _short import SHORT

from sim2d.cli import main

out = Path("renders/example_13")
out.mkdir(parents=True, exist_ok=True)
script = out / "formation_experiment.py"
main(["export", "robotarium", "formation_wedge", "--out", str(script)])  # numpy only: for the Robotarium
text = script.read_text()
if SHORT:  # the test suite's short mode: 300 iterations of the experiment
    text = text.replace("\nITERATIONS = ", "\nITERATIONS = 300  # ")
on_sim2d = out / "on_sim2d.py"
on_sim2d.write_text(text.replace("import rps.robotarium as", "import sim2d.robotarium as"))
os.environ["SIM2D_ROBOTARIUM_OUT"] = str(out / "run")
runpy.run_path(str(on_sim2d), run_name="__main__")  # prints the Robotarium's checks and sim2d's
main(["export", str(out / "run"), "--out", str(out / "run.mcap")])  # open it in Foxglove
