"""01 First run: load a shipped world, simulate it, read its headline numbers."""

from _short import periods

import sim2d

world = sim2d.load_world("sweep_line", [periods(800)])  # six robots form a line at a boundary
result = sim2d.simulate(world)
print(result.status, f"{result.trajectory.periods} periods in {result.wall_time:.2f} s")
for key in ("formation_error", "periods_to_form", "min_separation", "max_speed"):
    print(f"  {key} = {result.metrics[key]}")
