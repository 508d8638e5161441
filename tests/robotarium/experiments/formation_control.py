"""Distance-based formation control, in the style of the Robotarium's rps/examples/formation_control:
six robots hold a rigid formation (a rectangle of two triangles, its edges the graph's), each edge
pulling its ends by the error of its squared length."""

import numpy as np
import rps.robotarium as robotarium
from rps.utilities.barrier_certificates import create_single_integrator_barrier_certificate_with_boundary
from rps.utilities.graph import topological_neighbors
from rps.utilities.misc import generate_initial_conditions
from rps.utilities.transformations import create_si_to_uni_mapping

np.random.seed(5)
N = 6
iterations = 1500
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, sim_in_real_time=False,
                          initial_conditions=generate_initial_conditions(N, spacing=0.4, width=2.4, height=1.4))

L = np.array([[3, -1, 0, -1, 0, -1],
              [-1, 3, -1, 0, -1, 0],
              [0, -1, 2, -1, 0, 0],
              [-1, 0, -1, 3, -1, 0],
              [0, -1, 0, -1, 3, -1],
              [-1, 0, 0, 0, -1, 2]])
d = 0.4
ddiag = np.sqrt(5) * d
weights = np.array([[0, d, 0, d, 0, ddiag],
                    [d, 0, d, 0, d, 0],
                    [0, d, 0, ddiag, 0, 0],
                    [d, 0, ddiag, 0, d, 0],
                    [0, d, 0, d, 0, d],
                    [ddiag, 0, 0, 0, d, 0]])
formation_control_gain = 10
si_barrier_cert = create_single_integrator_barrier_certificate_with_boundary()
si_to_uni_dyn, uni_to_si_states = create_si_to_uni_mapping()

for k in range(iterations):
    x = r.get_poses()
    xi = uni_to_si_states(x)
    dxi = np.zeros((2, N))
    for i in range(N):
        for j in topological_neighbors(L, i):
            error = xi[:, j] - xi[:, i]
            dxi[:, i] += formation_control_gain * (np.linalg.norm(error) ** 2 - weights[i, j] ** 2) * error
    norms = np.linalg.norm(dxi, 2, 0)
    too_fast = norms > 0.15
    dxi[:, too_fast] *= 0.15 / norms[too_fast]
    dxi = si_barrier_cert(dxi, xi)
    r.set_velocities(np.arange(N), si_to_uni_dyn(dxi, x))
    r.step()

r.call_at_scripts_end()
