"""The Robotarium's robot and arena in numbers, and the sim2d world of an experiment on them.

The constants are those of the Robotarium's Python simulator
(robotarium/robotarium_python_simulator, `rps/robotarium_abc.py`, class
`ARobotarium`), which match its MATLAB `ARobotarium.m`; `BASE_LENGTH` is
the 0.105 m of `ARobotarium.m` and of the Python simulator before its
latest revision (which states 0.11 m). The Robotarium states no
acceleration limit: `ACCELERATION_LIMIT` is sim2d's assumption (docs/robotarium.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

TIME_STEP = 0.033  # s: one iteration of an experiment
MAX_LINEAR_VELOCITY = 0.2  # m/s
ROBOT_DIAMETER = 0.11  # m
WHEEL_RADIUS = 0.016  # m
BASE_LENGTH = 0.105  # m, between the wheels
COLLISION_DIAMETER = 0.135  # m: the Robotarium's "too close" check
COLLISION_OFFSET = 0.025  # m: ... between centres moved this far forward along each heading
BOUNDARIES = np.array([-1.6, 1.6, -1.0, 1.0])  # m: [x_min, x_max, y_min, y_max]
CENTER_OFFSET = 0.01  # m: the distance sensors' frame lies this far ahead of the axle
DISTANCE_SENSOR_ERROR = 0.03  # sigma / true distance
DISTANCE_SENSOR_DROPOUT_PROB = 0.035
DISTANCE_SENSOR_OUTLIER_PROB = 0.014
DISTANCE_SENSOR_RANGE = 1.2  # m
DISTANCE_SENSORS_ORIENTATION = np.array([  # each sensor's [x; y] (m) and heading (rad) on the robot
    [-0.04, 0.0, 0.04, 0.05, 0.04, 0.0, -0.04],
    [0.04, 0.06, 0.05, 0.0, -0.05, -0.06, -0.04],
    [math.pi, math.pi / 2, math.pi / 4, 0.0, -math.pi / 4, -math.pi / 2, -math.pi],
])
ENCODER_COUNTS_PER_REVOLUTION = 28
MOTOR_GEAR_RATIO = 100.37
IMU_ORIENTATION = np.array([0.0594 - 0.00319, 0.0344628 - 0.0475, 0.0])  # m, m, rad from the axle centre
ENCODER_NOISE_STD = 0.25  # counts, times sqrt(counts in the step)
ACCELEROMETER_NOISE_STDS = np.array([0.012929, 0.012127, 0.052979])  # m/s^2
GYRO_NOISE_STDS = np.array([0.001663, 0.001216, 0.002372])  # rad/s
ORIENTATION_NOISE_STD = 0.310830  # degrees
MAX_WHEEL_VELOCITY = MAX_LINEAR_VELOCITY / WHEEL_RADIUS  # rad/s: 12.5
MAX_ANGULAR_VELOCITY = 2.0 * (WHEEL_RADIUS / ROBOT_DIAMETER) * (MAX_LINEAR_VELOCITY / WHEEL_RADIUS)  # rad/s
MAX_ROBOTS = 50

ACCELERATION_LIMIT = 1.0  # m/s^2 at each wheel's rim: sim2d's assumption (0.2 m/s reached in 0.2 s)
MAX_ITERATIONS = 18_000  # iterations a sim2d experiment may run (594 s): its recording is sized for it
LIFTED = 1e12  # m/s^2: an acceleration limit that never binds
WALL_THICKNESS = 0.004  # m: an obstacle segment is a solid strip this wide
COMM_RANGE = 4.0  # m: every robot hears every other across the arena (the scripts exchange nothing)


def world_doc(poses: np.ndarray, obstacles: np.ndarray | None, seed: int, acceleration_limit: float | None,
              source: str) -> dict[str, Any]:
    """The world of an experiment: `poses` (3, N) GRITSbots (`diff_drive`, forward-Euler steps of
    TIME_STEP, the wheel-speed limit as the only cap, as the Robotarium thresholds), the (M, 2, 2)
    segment `obstacles` as solid strips WALL_THICKNESS wide, and the commands given from outside
    (`external`)."""
    accel = LIFTED if acceleration_limit is None else float(acceleration_limit)
    walls = [] if obstacles is None else [{"polygon": strip(a, b)} for a, b in np.asarray(obstacles, float)]
    return {
        "description": f"a Robotarium experiment ({source}) on sim2d's physics",
        "run": {"duration": MAX_ITERATIONS * TIME_STEP, "control_period": TIME_STEP,
                "physics_dt": TIME_STEP, "seed": seed},
        "robots": {"count": poses.shape[1], "model": "diff_drive", "radius": ROBOT_DIAMETER / 2,
                   "wheel_base": BASE_LENGTH, "wheel_radius": WHEEL_RADIUS,
                   "wheel_speed_max": MAX_WHEEL_VELOCITY, "v_max": None, "w_max": None,
                   "accel_max": accel, "angular_accel_max": 2.0 * accel / BASE_LENGTH,
                   "comm_range": COMM_RANGE, "deploy": {"poses": poses.T.tolist()},
                   "diff_drive": {"integration": "euler"}},
        "obstacle": walls,
        "controller": {"name": "external", "source": source},
        "task": {"kind": "consensus"},
    }


def strip(a: np.ndarray, b: np.ndarray) -> list[list[float]]:
    """The rectangle WALL_THICKNESS wide around the segment from `a` to `b` (its corners, anticlockwise)."""
    along = (b - a) / np.linalg.norm(b - a)
    side = 0.5 * WALL_THICKNESS * np.array([-along[1], along[0]])
    return [list(map(float, p)) for p in (a - side, b - side, b + side, a + side)]
