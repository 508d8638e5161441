"""Go to pose with a control-Lyapunov controller, in the style of the Robotarium's
rps/examples/go_to_pose: each robot drives to its goal pose until every robot is at its pose."""

import numpy as np
import rps.robotarium as robotarium
from rps.utilities.barrier_certificates import create_unicycle_barrier_certificate_with_boundary
from rps.utilities.controllers import create_clf_unicycle_pose_controller
from rps.utilities.misc import at_pose, generate_initial_conditions

np.random.seed(7)
N = 5
initial_conditions = generate_initial_conditions(N, spacing=0.5, width=2.4, height=1.4)
goal_points = generate_initial_conditions(N, spacing=0.5, width=2.4, height=1.4)
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, initial_conditions=initial_conditions,
                          sim_in_real_time=False)

unicycle_pose_controller = create_clf_unicycle_pose_controller()
uni_barrier_cert = create_unicycle_barrier_certificate_with_boundary()

x = r.get_poses()
r.step()
iterations = 0
while np.size(at_pose(x, goal_points)) != N and iterations < 3000:
    x = r.get_poses()
    dxu = unicycle_pose_controller(x, goal_points)
    dxu = uni_barrier_cert(dxu, x)
    r.set_velocities(np.arange(N), dxu)
    r.step()
    iterations += 1

np.save("goal_points.npy", goal_points)
r.call_at_scripts_end()
