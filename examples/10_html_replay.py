"""10 An interactive replay: one self-contained HTML page of a run, to open in any browser."""

from _short import periods

import sim2d
from sim2d.output.replay import write_replay

world = sim2d.load_world("sweep_failure", [periods(1400, 100)])
result = sim2d.simulate(world)
size = write_replay(world, result.trajectory, "renders/example_10.html")
print(f"renders/example_10.html: {size / 1e3:.0f} kB; the same from the shell: "
      "sim2d render RUN_DIR --out run.html")
