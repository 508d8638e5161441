"""The vectorised controllers against plain per-robot references, one robot at a time.

Each reference below is written from the law's statement (docs/algorithms.md),
for robot i alone, from its own row and its neighbours' messages only. Random
perceptions include robots with no neighbours and robots at the boundary, and
come with an exact channel or with messages that differ from the senders'
current values (a delayed or quantised channel, `Perception.messages`);
continuous random data keep clear of branch ties (a neighbour at exactly
the robot's q, a speed of exactly 0), which are checked
separately at the end of this file.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sim2d import controllers
from sim2d.sim.network import disk_graph
from sim2d.sim.sensing import BoundarySensor
from sim2d.types import CorridorInfo, Messages, Perception, SweepInfo, TaskInfo

T = 1.0
R_C = 1.5
SENSOR = BoundarySensor([(0.0, -20.0), (0.0, 20.0)], boundary_range=1.5)
TASK = TaskInfo(speed=0.3, heading_steps=20, landmarks=((0.0, 0.0), (6.0, 1.0)),
                sweep=SweepInfo(spacing=1.0, sweep_speed=0.05, side="right"),
                corridor=CorridorInfo(axis=((0.0, 3.0), (6.0, 4.0)), width=6.0, sweep_speed=0.05))


def random_perception(seed: int, n: int = 25, channel: bool = False) -> Perception:
    rng = np.random.default_rng(seed)
    pos = rng.uniform([0.1, 0.0], [4.5, 6.0], (n, 2))
    pos[-1] = [30.0, 30.0]  # a robot with no neighbours, far from everything
    heading = rng.uniform(0, np.pi, n)
    alive = np.ones(n, dtype=bool)
    messages = (Messages(pos + rng.normal(0.0, 0.3, pos.shape), heading + rng.normal(0.0, 0.3, n))
                if channel else None)
    return Perception(k=0, t=0.0, T=T, position=pos, heading=heading,
                      speed=np.zeros(n), alive=alive, neighbours=disk_graph(pos, alive, R_C),
                      boundary=SENSOR.view(pos, alive), task=TASK, messages=messages)


def heard(p: Perception, i: int) -> tuple[np.ndarray, np.ndarray]:
    """(positions, headings) as robot i knows them: its own row exact, the others' from messages."""
    if p.messages is None:
        return p.position, p.heading
    pos, heading = p.messages.position.copy(), p.messages.coordination.copy()
    pos[i], heading[i] = p.position[i], p.heading[i]
    return pos, heading


def neighbours_of(p: Perception, i: int) -> list[int]:
    g = p.neighbours
    return [int(j) for j in g.indices[g.indptr[i]:g.indptr[i + 1]]]


def command_of(name: str, params: dict, p: Perception):
    ctrl = controllers.CONTROLLERS.get(name)(**params)
    ctrl.reset(p.n, np.random.default_rng(0))
    return ctrl.step(p)


# ---- consensus -------------------------------------------------------------------------------

def cosine_weights(p: Perception, i: int) -> dict[int, float]:
    """Robot i's weights over itself and its neighbours (chapter 5, as written)."""
    mine = set(neighbours_of(p, i))
    if not mine:
        return {i: 1.0}
    w = {}
    for j in mine:
        theirs = set(neighbours_of(p, j))
        w[j] = 1.0 - len(mine & theirs) / math.sqrt(len(mine) * len(theirs))
    total = sum(w.values())
    if total > 1.0:
        w = {j: v / total for j, v in w.items()}
    w[i] = 1.0 - sum(w.values())
    return w


def consensus_reference(p: Perception, i: int, rule: str, weights: str) -> float:
    members = [i, *neighbours_of(p, i)]
    if weights == "uniform":
        w = {j: 1.0 / len(members) for j in members}
    else:
        w = cosine_weights(p, i)
    phi = heard(p, i)[1]
    if rule == "jadbabaie":
        return sum(w[j] * phi[j] for j in w)
    return math.atan2(sum(w[j] * math.sin(phi[j]) for j in w),
                      sum(w[j] * math.cos(phi[j]) for j in w))


@pytest.mark.parametrize("rule", ["jadbabaie", "vicsek"])
@pytest.mark.parametrize("weights", ["uniform", "cosine"])
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("channel", [False, True])
def test_consensus(rule, weights, seed, channel):
    p = random_perception(seed, channel=channel)
    cmd = command_of("consensus", {"rule": rule, "weights": weights}, p)
    for i in range(p.n):
        assert cmd.heading[i] == pytest.approx(consensus_reference(p, i, rule, weights), abs=1e-9)
        assert cmd.speed[i] == TASK.speed


# ---- quantized -------------------------------------------------------------------------------

def quantized_reference(p: Perception, i: int, rule: str, bias: str, mean: str) -> int:
    m_steps = TASK.heading_steps
    q = 2 * math.pi / m_steps
    heading = heard(p, i)[1]
    level = {j: round((heading[j] % (2 * math.pi)) / q) % m_steps for j in range(p.n)}
    nb = neighbours_of(p, i)

    def vector_level(js: list[int], rounding: str) -> int:
        a = math.atan2(sum(math.sin(level[j] * q) for j in js),
                       sum(math.cos(level[j] * q) for j in js)) % (2 * math.pi)
        x = a / q
        return (math.floor(x + 1e-9) if rounding == "floor" else math.ceil(x - 1e-9)) % m_steps

    if mean == "raw":
        floor_rule = (level[i] + sum(level[j] for j in nb)) // (1 + len(nb))
    else:
        floor_rule = vector_level([i, *nb], "floor")
    if rule == "floor":
        return floor_rule
    if mean == "raw":
        d = len(nb) * level[i] - sum(level[j] for j in nb)
    else:
        half = m_steps // 2
        d = sum((level[i] - level[j] + half) % m_steps - half for j in nb)
    if not nb or d == 0:
        return level[i]
    if abs(d) <= len(nb):
        if mean == "raw":
            s = sum(level[j] for j in nb)
            return s // len(nb) if bias == "floor" else -((-s) // len(nb))
        return vector_level(nb, bias)
    return floor_rule


@pytest.mark.parametrize(("rule", "bias", "mean"), [
    ("floor", "floor", "raw"), ("floor", "floor", "vector"), ("biased", "floor", "raw"),
    ("biased", "ceil", "raw"), ("biased", "floor", "vector"), ("biased", "ceil", "vector")])
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("channel", [False, True])
def test_quantized(rule, bias, mean, seed, channel):
    p = random_perception(seed, channel=channel)
    cmd = command_of("quantized", {"rule": rule, "bias": bias, "mean": mean}, p)
    q = 2 * math.pi / TASK.heading_steps
    for i in range(p.n):
        assert cmd.heading[i] == pytest.approx(quantized_reference(p, i, rule, bias, mean) * q,
                                               abs=1e-9)


# ---- sweep -----------------------------------------------------------------------------------

D, V0 = TASK.sweep.spacing, TASK.sweep.sweep_speed


def sweep_reference(p: Perception, i: int, weights: str, rule: str) -> tuple[float, float]:
    """docs/algorithms.md, "Sweep", for robot i, literally."""
    s, phi = heard(p, i)
    view = p.boundary
    nb = neighbours_of(p, i)
    det = bool(view.detected[i])
    members = [("robot", i), *[("robot", j) for j in nb]] + ([("boundary", -1)] if det else [])
    if det:
        f = view.point[i]
        phi0 = phi[i] + math.atan2(math.sin(view.direction[i] - phi[i]),
                                   math.cos(view.direction[i] - phi[i]))
        t = np.array([math.cos(phi0), math.sin(phi0)])
    heading_of = {m: (phi[m[1]] if m[0] == "robot" else phi0) for m in members}
    point_of = {m: (s[m[1]] if m[0] == "robot" else f) for m in members}
    k = len(members)
    if weights == "boundary" and det:
        nu = np.array([-t[1], t[0]])

        def dist(m):
            return -1.0 if m[0] == "boundary" else abs((s[m[1]] - f) @ nu)

        ranked = sorted(members, key=lambda m: (dist(m), m[1] if m[0] == "robot" else -1))
        total = k * (k + 1) / 2
        w = {m: (k - r) / total for r, m in enumerate(ranked)}
        mw = {m: (r + 1) / total for r, m in enumerate(ranked)}
    else:
        w = mw = {m: 1.0 / k for m in members}
    theta = sum(w[m] * heading_of[m] for m in members)
    e_t = np.array([math.cos(theta), math.sin(theta)])
    e_l = np.array([math.sin(theta), -math.cos(theta)])
    c_big = sum(mw[m] * (point_of[m] @ e_t) for m in members)
    c_own = s[i] @ e_t
    sigma = 1.0  # the robots are on the right of the boundary
    own = sigma * (s[i] @ e_l)
    others = [sigma * (s[j] @ e_l) for j in nb]
    below = [x for x in others if x < own]
    above = [x for x in others if x > own]
    left = max(below) if below else None
    right = min(above) if above else None
    if det:
        along = t @ e_t
        b = f if abs(along) < 1e-6 else f + ((c_big - f @ e_t) / along) * t
        qb = sigma * (b @ e_l)
        if rule == "corrected":
            if qb >= own:
                left = qb
                if right is not None and right <= qb:
                    right = None
            elif left is None or qb > left:
                left = qb
        else:
            if qb <= own:
                right = qb
            if qb >= own:
                left = qb
    if left is not None and right is not None:
        target = (left + right) / 2
    elif left is not None:
        target = (left + own + D) / 2
    elif right is not None:
        target = (right + own - D) / 2
    else:
        target = own
    vbar = sigma * (target - own) / T
    vhat = (c_big - c_own + V0 * T) / T
    vel = vbar * e_l + vhat * e_t
    speed = float(np.hypot(*vel))
    return speed, (theta if speed < 1e-12 else math.atan2(vel[1], vel[0]))


@pytest.mark.parametrize("weights", ["uniform", "boundary"])
@pytest.mark.parametrize("rule", ["corrected", "as_written"])
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("channel", [False, True])
def test_sweep(weights, rule, seed, channel):
    p = random_perception(seed, channel=channel)
    assert p.boundary.detected.sum() >= 3  # some robots sense the boundary
    cmd = command_of("sweep", {"weights": weights, "boundary_rule": rule}, p)
    for i in range(p.n):
        speed, heading = sweep_reference(p, i, weights, rule)
        assert cmd.speed[i] == pytest.approx(speed, abs=1e-9), i
        assert math.remainder(cmd.heading[i] - heading, 2 * math.pi) == pytest.approx(0, abs=1e-9)


# ---- barrier and corridor --------------------------------------------------------------------

def between_reference(q: float, others: list[float], low: float, high: float, g: float) -> float:
    below = [x for x in others if x < q]
    above = [x for x in others if x > q]
    q_l = low if q <= low else max([*below, low])
    q_r = high if q >= high else min([*above, high])
    return q + g * ((q_l + q_r) / 2 - q)


@pytest.mark.parametrize("gain", [0.5, 1.0])
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("channel", [False, True])
def test_barrier(gain, seed, channel):
    p = random_perception(seed, channel=channel)
    cmd = command_of("barrier", {"gain": gain}, p)
    l1, l2 = (np.array(x) for x in TASK.landmarks)
    span = np.linalg.norm(l2 - l1)
    u = (l2 - l1) / span
    u_perp = np.array([-u[1], u[0]])
    for i in range(p.n):
        q = (p.position[i] - l1) @ u
        r = (p.position[i] - l1) @ u_perp
        s = heard(p, i)[0]
        others = [(s[j] - l1) @ u for j in neighbours_of(p, i)]
        target = l1 + between_reference(q, others, 0.0, span, gain) * u + (1 - gain) * r * u_perp
        step = target - p.position[i]
        assert cmd.speed[i] == pytest.approx(np.hypot(*step) / T, abs=1e-9)
        assert cmd.heading[i] == pytest.approx(math.atan2(step[1], step[0]), abs=1e-9)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("channel", [False, True])
def test_corridor(seed, channel):
    p = random_perception(seed, channel=channel)
    cmd = command_of("corridor", {}, p)
    a, b = (np.array(x) for x in TASK.corridor.axis)
    m = (b - a) / np.linalg.norm(b - a)
    normal = np.array([m[1], -m[0]])
    centre, half = normal @ a, TASK.corridor.width / 2
    for i in range(p.n):
        nb = neighbours_of(p, i)
        s = heard(p, i)[0]
        q = s[i] @ normal
        across = between_reference(q, [s[j] @ normal for j in nb], centre - half, centre + half, 0.5)
        along = np.mean([s[j] @ m for j in [i, *nb]]) + V0 * T
        step = across * normal + along * m - p.position[i]
        assert cmd.speed[i] == pytest.approx(np.hypot(*step) / T, abs=1e-9)
        assert cmd.heading[i] == pytest.approx(math.atan2(step[1], step[0]), abs=1e-9)


# ---- ties ------------------------------------------------------------------------------------

def test_ties_a_neighbour_at_the_same_q_is_on_neither_side_and_zero_speed_keeps_theta():
    # two robots side by side at the same distance from B, heading along it, already moving at
    # v_0 in formation terms: neither is the other's left or right neighbour
    pos = np.array([[3.0, 0.0], [3.0, 1.0]])
    alive = np.ones(2, dtype=bool)
    p = Perception(k=0, t=0.0, T=T, position=pos, heading=np.full(2, math.pi / 2),
                   speed=np.zeros(2), alive=alive, neighbours=disk_graph(pos, alive, R_C),
                   boundary=SENSOR.view(pos, alive), task=replace(TASK, sweep=replace(TASK.sweep, sweep_speed=0.0)))
    cmd = command_of("sweep", {}, p)
    # q = s . e_L = x for theta = pi/2: equal q, so each has no neighbour on either side (Q = q_i)
    # and C = c_ii + (mean of the along-track coordinates - own): the two move toward each other
    assert cmd.speed == pytest.approx([0.5, 0.5])
    assert cmd.heading == pytest.approx([math.pi / 2, -math.pi / 2])
    still = Perception(k=0, t=0.0, T=T, position=pos[:1], heading=np.array([math.pi / 2]),
                       speed=np.zeros(1), alive=alive[:1], neighbours=disk_graph(pos[:1], alive[:1], R_C),
                       boundary=SENSOR.view(pos[:1], alive[:1]),
                       task=replace(TASK, sweep=replace(TASK.sweep, spacing=3.0, sweep_speed=0.0)))
    lone = command_of("sweep", {}, still)
    assert lone.speed[0] == 0.0 and lone.heading[0] == math.pi / 2  # v = 0: heading Theta
