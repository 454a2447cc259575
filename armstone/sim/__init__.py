"""armstone.sim: the simulated Armstone and the closed loop that prints a layer on it.

Light to import (numpy only); pybullet, placo and mcap load inside the functions that use them.

- :class:`SimTrace` (``trace.npz``): one layer at the policy rate, truth and estimate, commands,
  references, solver statistics; :class:`DepositedBead` (``bead.npz``): the bead actually laid;
- :mod:`~armstone.sim.plant` (pybullet robot, 50 Hz holonomic base with breakaway friction and slip,
  100 Hz arm velocity interface with low-speed jitter, end-effector sag),
  :mod:`~armstone.sim.localisation` (external, odometry, SLAM);
- :func:`~armstone.sim.loop.run_layer` (the closed loop), :mod:`~armstone.sim.session` (a print layer
  from references to files), :mod:`~armstone.sim.layer_run` (a layer of a run from plain settings to
  its metrics: what the ``simulate`` stage calls), :mod:`~armstone.sim.run_labels` (what a trace's
  ``meta`` says the run was, for the evaluation's labels), :class:`SimulationDiverged`.
"""

from armstone.sim.bead import DepositedBead
from armstone.sim.errors import SimulationDiverged, SimulationError
from armstone.sim.trace import SimTrace

__all__ = ["DepositedBead", "SimTrace", "SimulationDiverged", "SimulationError"]
