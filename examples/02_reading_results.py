"""02 Reading results: a run folder (summary.json, trajectory.npz) written and read back."""

from _short import periods

import sim2d

result = sim2d.simulate(sim2d.load_world("barrier_landmarks", [periods(300)]))
sim2d.write_run(result, "renders/example_02")
summary = sim2d.read_summary("renders/example_02")
traj = sim2d.read_trajectory("renders/example_02")
print(summary["world"], summary["status"], "seed", summary["seed"])
print("positions", traj.position.shape, "(periods + 1, robots, 2); targets", traj.target.shape)
print("links in the last period:", len(traj.period_links(traj.periods)))
print("largest distance to a target at the end:", summary["metrics"]["formation_error"])
