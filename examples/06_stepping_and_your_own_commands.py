"""06 Stepping a run: look between periods, and drive the robots with commands of your own."""

import numpy as np
from _short import periods

from sim2d import Simulation, load_world
from sim2d.types import Command

sim = Simulation(load_world("sweep_line", [periods(200)]))
obs = sim.reset()
while not sim.done:
    k = obs.perception.k
    if k < 10:  # the first ten periods: every robot drives east at 0.1 m/s
        obs = sim.step(Command(speed=np.full(obs.perception.n, 0.1), heading=np.zeros(obs.perception.n)))
    else:  # then the world's controller takes over
        obs = sim.step()
    if k % 50 == 0:
        links = obs.perception.neighbours.nnz // 2
        print(k, "mean x", obs.state.position[:, 0].mean().round(3), "links", links)
print(sim.result().status, sim.result().metrics["formation_error"])
