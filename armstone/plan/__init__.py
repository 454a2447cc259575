"""armstone.plan: task-consistent base path planning (TCPP) on OMPL, shortcut and relax, feasible regions.

Importing the package loads none of its modules: a stage's config, derived from the settings
modules (``tcpp_settings``, ``transit_settings``, ``smooth_settings``, ``regions_settings``), loads
without the planner. Import from the modules (numpy only at import; OMPL, scipy load inside the
functions that need them):

- result objects, each owning its file: ``path.BasePath`` (``nodes.npz``), ``path.Transits``
  (``transits.npz``), ``reference.BaseReference`` (``reference.npz``), ``regions.FeasibleRegions``
  (``regions.npz``), ``problem.ValiditySpec`` (``validity.json``);
- the layer problem: ``track.LayerTrack`` (p(s) and the planning chart), ``validity.TaskValidity``
  (isValid), ``validity.MotionChecker`` (dense motion checks), ``problem.layer_problem``,
  ``inputs.load_inputs``;
- the steps: ``tcpp.plan_layer`` (RRT*), ``transit.plan_transit``, ``shortcut.shortcut``,
  ``relax.relax``, ``smoothing.smooth_layer``, ``reference.time_stamp``,
  ``regions.feasible_regions``;
- ``distance.tcpp_distance``, the authors' planner distance; ``diagnose.PlanningStuck``, the error
  of a layer the robot cannot follow.
"""
