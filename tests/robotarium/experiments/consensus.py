"""Consensus on a cycle graph, in the style of the Robotarium's rps/examples/consensus: each robot moves
toward its two neighbours on the cycle (single-integrator consensus), mapped to unicycle commands,
with the Robotarium's barrier certificates keeping the robots apart."""

import numpy as np
import rps.robotarium as robotarium
from rps.utilities.barrier_certificates import create_single_integrator_barrier_certificate_with_boundary
from rps.utilities.graph import cycle_GL, topological_neighbors
from rps.utilities.misc import generate_initial_conditions
from rps.utilities.transformations import create_si_to_uni_dynamics_with_backwards_motion

np.random.seed(3)
N = 8
iterations = 1000
initial_conditions = generate_initial_conditions(N, spacing=0.4, width=2.6, height=1.6)
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, initial_conditions=initial_conditions,
                          sim_in_real_time=False)

L = cycle_GL(N)
si_barrier_cert = create_single_integrator_barrier_certificate_with_boundary()
si_to_uni_dyn = create_si_to_uni_dynamics_with_backwards_motion()

for k in range(iterations):
    x = r.get_poses()
    dxi = np.zeros((2, N))
    for i in range(N):
        for j in topological_neighbors(L, i):
            dxi[:, i] += x[:2, j] - x[:2, i]
    dxi = si_barrier_cert(dxi, x[:2, :])
    dxu = si_to_uni_dyn(dxi, x)
    r.set_velocities(np.arange(N), dxu)
    r.step()

r.call_at_scripts_end()
