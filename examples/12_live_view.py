"""12 A run live: watch it in your browser, pause, step, drag, fail and add robots; each a world event."""

import numpy as np
from _short import SHORT, periods

import sim2d
from sim2d.live import serve

server = serve("sweep_line", set=[periods(800, 40)], speed=0 if SHORT else 2, out="renders/example_12",
               block=False)
print("open", server.url, "in a browser; the page's stop button (or Ctrl-C here) ends the run")
if SHORT:  # the test suite steers from here what a hand would steer on the page
    server.run.command("pause").wait()
    server.run.command("move", robot=0, x=3.0, y=1.0).wait()
    server.run.command("fail", robot=1).wait()
    server.run.command("add", x=4.0, y=-1.0).wait()
    server.stop()
try:
    result = server.wait()
except KeyboardInterrupt:
    server.stop()
    result = server.wait()
world = sim2d.read_world("renders/example_12")
print(result.status, result.trajectory.periods, "periods,", len(world.event), "events:",
      [e.model_dump(exclude_defaults=True) for e in world.event])
again = sim2d.simulate(world).trajectory
print("the folder's world runs again to the same positions:",
      np.array_equal(again.position, sim2d.read_trajectory("renders/example_12").position))
