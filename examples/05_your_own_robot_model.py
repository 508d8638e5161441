"""05 Your own robot model: a plugin class for robots.model, checked, and run against the ideal one."""

from pathlib import Path

from _short import periods

import sim2d
from sim2d.world.loading import model_class

plugin = Path(__file__).with_name("sluggish.py")
for model in ("ideal_unicycle", "sluggish:Sluggish"):
    world = sim2d.load_world("barrier_landmarks", [periods(400), f"robots.model={model}"], plugins=[plugin])
    if ":" in model:
        print(sim2d.check_model(model_class(world), world))
    m = sim2d.simulate(world).metrics
    print(f"{model}: periods to form {m['periods_to_form']}, final error {m['formation_error']:.2g} m")
