"""armstone.sim: the simulated Armstone and the closed loop that prints a layer on it.

Light to import: the package loads its errors only (the trace and the bead on first use, numpy with
them); pybullet, placo and mcap load inside the functions that use them.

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

from typing import Any

from armstone.sim.errors import SimulationDiverged, SimulationError

__all__ = ["DepositedBead", "SimTrace", "SimulationDiverged", "SimulationError"]


def __getattr__(name: str) -> Any:
    """The files' classes load on first use: the simulate stage's config needs the settings only."""
    if name == "SimTrace":
        from armstone.sim.trace import SimTrace

        return SimTrace
    if name == "DepositedBead":
        from armstone.sim.bead import DepositedBead

        return DepositedBead
    raise AttributeError(f"module 'armstone.sim' has no attribute {name!r}")
