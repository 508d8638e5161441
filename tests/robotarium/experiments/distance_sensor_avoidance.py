"""Obstacle avoidance by distance sensors, in the style of the Robotarium's
rps/examples/sensors/distance_sensor_avoidance: each robot drives ahead and turns away from whatever
its front sensors read nearer than a threshold; walls around and across the arena."""

import numpy as np
import rps.robotarium as robotarium

N = 3
iterations = 1500
obstacles = np.array([[[-1.5, -0.9], [1.5, -0.9]], [[1.5, -0.9], [1.5, 0.9]],
                      [[1.5, 0.9], [-1.5, 0.9]], [[-1.5, 0.9], [-1.5, -0.9]],
                      [[-0.6, -0.5], [-0.6, 0.5]], [[0.6, -0.5], [0.6, 0.5]]])
initial_conditions = np.array([[-1.2, 0.0, 1.2], [0.0, 0.0, 0.0], [0.0, np.pi / 2, np.pi]])
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, initial_conditions=initial_conditions,
                          sim_in_real_time=False, use_distance_sensors=True, obstacles=obstacles)

threshold = 0.3
front = [1, 2, 3, 4, 5]  # the sensors at pi/2, pi/4, 0, -pi/4 and -pi/2
turning = np.zeros(N)  # the way each robot turns away (+1 left, -1 right), kept until it is clear
for k in range(iterations):
    x = r.get_poses()
    distances = r.get_distances()
    dxu = np.zeros((2, N))
    for i in range(N):
        readings = distances[front, i]
        near = (readings >= 0) & (readings < threshold)
        if near[1:4].any():  # something ahead: turn on the spot, away from the nearer side
            if turning[i] == 0:
                left = readings[:2][(readings[:2] >= 0)]
                right = readings[3:][(readings[3:] >= 0)]
                turning[i] = 1.0 if (left.min() if left.size else 9.0) > (right.min() if right.size else 9.0) else -1.0
            dxu[:, i] = [0.0, 1.5 * turning[i]]
        else:
            turning[i] = 0
            dxu[:, i] = [0.1, 0.0]
    r.set_velocities(np.arange(N), dxu)
    r.step()

r.call_at_scripts_end()
