"""What a GRITSbot's sensors read, measured on sim2d's bodies: distance sensors, encoders, the IMU.

Each function takes the true state sim2d computed (poses (3, N), the
bodies' speeds and turn rates) and adds the Robotarium's noise model with
the constants of `sim2d.robotarium.gritsbot`, drawn from the generator
given (so an experiment's readings are reproducible from its seed).
"""

from __future__ import annotations

import numpy as np

from sim2d.robotarium import gritsbot as g


def mounts(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each distance sensor's origin (N, 7, 2) and unit direction (N, 7, 2) in the world: the layout
    `DISTANCE_SENSORS_ORIENTATION` on each robot, its frame `CENTER_OFFSET` ahead of the axle."""
    theta = poses[2][:, None]
    local = g.DISTANCE_SENSORS_ORIENTATION
    mx, my = local[0] + g.CENTER_OFFSET, local[1]
    c, s = np.cos(theta), np.sin(theta)
    origin = np.stack([poses[0][:, None] + c * mx - s * my, poses[1][:, None] + s * mx + c * my], axis=-1)
    angle = theta + local[2]
    return origin, np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def true_distances(poses: np.ndarray, segments: np.ndarray, radius: float) -> np.ndarray:
    """(7, N) distance along each ray to the nearest wall segment ((M, 2, 2) start and end points)
    or other robot's disc of `radius` (0 from a sensor inside one); inf where nothing is within
    DISTANCE_SENSOR_RANGE."""
    origin, direction = mounts(poses)
    n = poses.shape[1]
    best = np.full((n, 7), np.inf)
    if len(segments):
        a, b = segments[:, 0], segments[:, 1]  # (M, 2)
        s = b - a
        rel = a[None, None] - origin[:, :, None]  # (N, 7, M, 2)
        d = direction[:, :, None]
        cross = d[..., 0] * s[..., 1] - d[..., 1] * s[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (rel[..., 0] * s[..., 1] - rel[..., 1] * s[..., 0]) / cross
            u = (rel[..., 0] * d[..., 1] - rel[..., 1] * d[..., 0]) / cross
        hit = (np.abs(cross) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
        best = np.minimum(best, np.where(hit, t, np.inf).min(axis=-1))
    centre = poses[:2].T  # (N, 2)
    to = centre[None, None] - origin[:, :, None]  # (N, 7, N, 2)
    along = (to * direction[:, :, None]).sum(-1)
    perp2 = (to * to).sum(-1) - along * along
    half = np.sqrt(np.maximum(radius * radius - perp2, 0.0))
    inside = (to * to).sum(-1) <= radius * radius  # a sensor pressed into another robot reads 0
    dist = np.where(inside, 0.0, along - half)
    hit = ((perp2 <= radius * radius) & (dist >= 0) | inside) & ~np.eye(n, dtype=bool)[:, None, :]
    best = np.minimum(best, np.where(hit, dist, np.inf).min(axis=-1))
    best[best > g.DISTANCE_SENSOR_RANGE] = np.inf
    return best.T


def distances(true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The readings of `true` distances (7, N) under the Robotarium's sensor model: -1 where nothing
    is in range or the reading drops out (DISTANCE_SENSOR_DROPOUT_PROB), a uniform value in range for
    an outlier (DISTANCE_SENSOR_OUTLIER_PROB), else the distance with Gaussian noise of
    DISTANCE_SENSOR_ERROR times it, clipped to [0, range]."""
    found = np.isfinite(true)
    drop = rng.random(true.shape) < g.DISTANCE_SENSOR_DROPOUT_PROB
    outlier = rng.random(true.shape) < g.DISTANCE_SENSOR_OUTLIER_PROB
    uniform = rng.uniform(0.0, g.DISTANCE_SENSOR_RANGE, true.shape)
    sigma = g.DISTANCE_SENSOR_ERROR * np.where(found, true, 0.0)
    noisy = np.clip(true + sigma * rng.standard_normal(true.shape), 0.0, g.DISTANCE_SENSOR_RANGE)
    reading = np.where(outlier, uniform, noisy)
    return np.where(found & ~drop, reading, -1.0)


def endpoints(poses: np.ndarray, readings: np.ndarray) -> np.ndarray:
    """(2, 7, N) the point each reading puts its obstacle at; NaN where a sensor reads -1."""
    origin, direction = mounts(poses)
    r = readings.T[..., None]
    points = np.where(r >= 0, origin + r * direction, np.nan)  # (N, 7, 2)
    return points.transpose(2, 1, 0)


def wheel_turns(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """(2, N) the left and right wheel angles (rad) that roll each robot from pose `before` to `after`
    (3, N) without slipping: the distance along the mid heading and the turn."""
    turn = np.angle(np.exp(1j * (after[2] - before[2])))
    mid = before[2] + 0.5 * turn
    ahead = (after[0] - before[0]) * np.cos(mid) + (after[1] - before[1]) * np.sin(mid)
    half = 0.5 * g.BASE_LENGTH * turn
    return np.vstack([ahead - half, ahead + half]) / g.WHEEL_RADIUS


def encoder_counts(turns: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(2, N) whole encoder counts of wheel `turns` (rad), with the Robotarium's noise: a standard
    deviation of ENCODER_NOISE_STD times the square root of the counts (at least one)."""
    counts = turns * (g.ENCODER_COUNTS_PER_REVOLUTION * g.MOTOR_GEAR_RATIO / (2.0 * np.pi))
    sigma = g.ENCODER_NOISE_STD * np.sqrt(np.maximum(np.abs(counts), 1.0))
    return np.round(counts + sigma * rng.standard_normal(counts.shape))


def accelerations(speed: np.ndarray, turn_rate: np.ndarray, speed_before: np.ndarray,
                  turn_rate_before: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(3, N) the accelerometer in the robot's frame (x forward, y left, z up, m/s^2): the measured
    change of forward speed and turn rate over a time step at the IMU's lever arm, the centripetal
    term, gravity, and the Robotarium's noise."""
    n = len(speed)
    linear = (speed - speed_before) / g.TIME_STEP
    angular = (turn_rate - turn_rate_before) / g.TIME_STEP
    ix, iy = g.IMU_ORIENTATION[0], g.IMU_ORIENTATION[1]
    true = np.vstack([linear - angular * iy - turn_rate ** 2 * ix,
                      angular * ix - turn_rate ** 2 * iy,
                      np.full(n, -9.81)])
    return true + g.ACCELEROMETER_NOISE_STDS[:, None] * rng.standard_normal((3, n))


def gyros(turn_rate: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(3, N) the gyroscope (rad/s): the measured turn rate about z, and noise on every axis."""
    n = len(turn_rate)
    true = np.vstack([np.zeros(n), np.zeros(n), turn_rate])
    return true + g.GYRO_NOISE_STDS[:, None] * rng.standard_normal((3, n))


def orientations(heading: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(N,) the fused orientation estimate (degrees in [0, 360)): the heading with its noise."""
    return np.mod(np.degrees(heading) + g.ORIENTATION_NOISE_STD * rng.standard_normal(len(heading)), 360.0)
