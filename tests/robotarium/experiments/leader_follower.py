"""Leader-follower, in the style of the Robotarium's rps/examples/leader_follower_static: robot 0 visits
four waypoints in turn; the others follow it in a chain by distance-based formation control."""

import numpy as np
import rps.robotarium as robotarium
from rps.utilities.barrier_certificates import create_single_integrator_barrier_certificate_with_boundary
from rps.utilities.controllers import create_si_position_controller
from rps.utilities.graph import topological_neighbors
from rps.utilities.transformations import create_si_to_uni_mapping

N = 4
iterations = 3600
initial_conditions = np.array([[0.0, -0.4, -0.8, -1.2], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, initial_conditions=initial_conditions,
                          sim_in_real_time=False)

waypoints = np.array([[-1.0, -1.0, 1.0, 1.0], [0.6, -0.6, -0.6, 0.6]])
close_enough = 0.05
desired_distance = 0.3
formation_control_gain = 10
L = np.array([[1, -1, 0, 0], [-1, 2, -1, 0], [0, -1, 2, -1], [0, 0, -1, 1]])
si_barrier_cert = create_single_integrator_barrier_certificate_with_boundary()
leader_controller = create_si_position_controller(velocity_magnitude_limit=0.1)
si_to_uni_dyn, uni_to_si_states = create_si_to_uni_mapping()

state = 0
visited = 0
for t in range(iterations):
    x = r.get_poses()
    xi = uni_to_si_states(x)
    dxi = np.zeros((2, N))
    for i in range(1, N):
        for j in topological_neighbors(L, i):
            error = xi[:, j] - xi[:, i]
            dxi[:, i] += formation_control_gain * (np.linalg.norm(error) ** 2 - desired_distance ** 2) * error
    waypoint = waypoints[:, state].reshape((2, 1))
    dxi[:, [0]] = leader_controller(x[:2, [0]], waypoint)
    if np.linalg.norm(x[:2, [0]] - waypoint) < close_enough:
        state = (state + 1) % 4
        visited += 1
    norms = np.linalg.norm(dxi, 2, 0)
    too_fast = norms > 0.15
    dxi[:, too_fast] *= 0.15 / norms[too_fast]
    dxi = si_barrier_cert(dxi, xi)
    r.set_velocities(np.arange(N), si_to_uni_dyn(dxi, x))
    r.step()

np.save("visited.npy", np.array(visited))
r.call_at_scripts_end()
