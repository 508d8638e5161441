"""04 Your own controller: a class in a plugin file, named stem:Class, checked, then run."""

from pathlib import Path

from _short import periods

import sim2d
from sim2d.world.loading import controller_class

plugin = Path(__file__).with_name("centroid.py")  # on the command line: sim2d run WORLD --plugin centroid.py
world = sim2d.load_world("consensus_random_66", [periods(100), "controller={name = 'centroid:Centroid'}"],
                         plugins=[plugin])
print(sim2d.check_controller(controller_class(world), world))  # protocol, shapes, determinism, locality
result = sim2d.simulate(world)
print("closest approach", result.metrics["min_separation"], "m; status", result.status)
