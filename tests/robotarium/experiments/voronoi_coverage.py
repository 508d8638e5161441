"""Voronoi coverage, in the style of the Robotarium's rps/examples/coverage: each robot moves toward the
centroid of its Voronoi cell of the arena (Lloyd's algorithm over a grid of the arena's points)."""

import numpy as np
import rps.robotarium as robotarium
from rps.utilities.barrier_certificates import create_single_integrator_barrier_certificate_with_boundary
from rps.utilities.misc import generate_initial_conditions
from rps.utilities.transformations import create_si_to_uni_dynamics

np.random.seed(11)
N = 6
iterations = 1200
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, sim_in_real_time=False,
                          initial_conditions=generate_initial_conditions(N, spacing=0.3, width=1.2, height=0.8))

x_min, x_max, y_min, y_max = -1.5, 1.5, -0.9, 0.9
res = 0.05
X, Y = np.meshgrid(np.arange(x_min, x_max + res / 2, res), np.arange(y_min, y_max + res / 2, res))
points = np.vstack([X.ravel(), Y.ravel()])
si_barrier_cert = create_single_integrator_barrier_certificate_with_boundary()
si_to_uni_dyn = create_si_to_uni_dynamics()
costs = []

for k in range(iterations):
    x = r.get_poses()
    squared = ((points[:, :, None] - x[:2, None, :]) ** 2).sum(axis=0)
    nearest = np.argmin(squared, axis=1)
    costs.append(squared[np.arange(points.shape[1]), nearest].sum() * res * res)
    dxi = np.zeros((2, N))
    for i in range(N):
        cell = points[:, nearest == i]
        if cell.shape[1]:
            dxi[:, i] = cell.mean(axis=1) - x[:2, i]
    dxi = si_barrier_cert(dxi, x[:2, :])
    r.set_velocities(np.arange(N), si_to_uni_dyn(dxi, x))
    r.step()

np.save("costs.npy", np.array(costs))
r.call_at_scripts_end()
