"""What one simulated layer recorded, at the policy rate (100 Hz): :class:`SimTrace`.

The trace holds both the truth (what the evaluation compares) and what the controller saw (the
localisation estimate), the commands sent, the references, and the solver's statistics. It is the
contract between the ``simulate`` stage and the ``evaluate`` and ``report`` stages: its fields and
its file format (``trace.npz``, written by :meth:`SimTrace.save`) are kept stable.

Wall-clock figures (each solve's ``solve_time_s``, ``meta["wall_time_s"]`` and the CPU time
``meta["cpu_time_s"]``, which varies from run to run as well) are not results: the
trace file leaves them out, so it is the same for the same inputs, and they go to a separate
timings file (``save(path, timings_path)``) that :meth:`SimTrace.load` reads back beside it.

Frames and conventions (docs/dataflow.md): base poses are ``(x, y, yaw)`` of ``world2base``; end
effector poses are ``world2nozzle`` as ``(x, y, z, qw, qx, qy, qz)``; base velocities and commands
are in the base frame.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from armstone.io.artifact_files import LayerFile, open_npz, save_npz_deflate
from armstone.io.grid_delta import from_grid_delta, grid_delta

FORMAT = "armstone.sim.trace/7"
#: Formats still read: /6 stored every :data:`GRIDDED` field as its float32 values, in LZMA members
#: (:func:`armstone.io.artifact_files.save_npz_lzma`; the same values, 11.0 MB a bowtie layer, but 15-18 s
#: of CPU to write against 0.6-0.8 s); /5 had its float32 fields off the :data:`GRID` (read alike), in
#: deflated members; /4 had no ``nozzle_speed_plan`` (read as NaN); /3 stored every float as float64; /2
#: also held the wall-clock fields itself; /1 also had one symmetric ``region_r`` (read as both bounds).
_FORMAT_V6 = "armstone.sim.trace/6"
_FORMAT_V5 = "armstone.sim.trace/5"
_FORMAT_V4 = "armstone.sim.trace/4"
_FORMAT_V3 = "armstone.sim.trace/3"
_FORMAT_V2 = "armstone.sim.trace/2"
_FORMAT_V1 = "armstone.sim.trace/1"
TIMINGS_FORMAT = "armstone.sim.trace-timings/1"
#: Array fields that hold wall-clock times, written to the timings file, never to the trace.
WALL_CLOCK = ("solve_time_s",)
#: ``meta`` entries that differ from run to run (wall and CPU time of the layer's simulation, s; the
#: wall time of a faulted layer's re-plans, all and the longest, :mod:`armstone.sim.recovery`):
#: kept in the timings file, never in the trace.
TIMING_META = ("wall_time_s", "cpu_time_s", "replan_time_s", "replan_time_max_s")

#: Fields stored as float32 (read back as float64). What the precision allows: they are poses,
#: velocities, commands and barrier values within a few metres (or radians) of zero, where float32's
#: 24-bit mantissa keeps 0.24 um (or 0.24 urad) below 4 m (rad), 1/4000 of the 1 mm the evaluation
#: resolves and below the servo's 0.6 mrad tracking; the closed loop and the simulate metrics use
#: the float64 arrays before they are written. Time ``t_s`` and arc length ``s_m`` stay float64:
#: float32 would step by 0.12 ms at a 1,731 s layer's end, and they pair samples with the design.
#: Half the file: a bowtie layer's trace drops from 79 MB to about 41 MB (24 MB deflated; on the
#: grid 11 MB as LZMA, 13 MB as deflated step differences, :data:`DELTA_SUFFIX`).
FLOAT32 = ("base_true", "base_est", "base_ref", "region_r_minus", "region_r_plus", "base_vel_true", "q", "u_cmd",
           "ee_ref", "ee_true", "barrier", "nozzle_speed_plan")
#: The absolute step the :data:`FLOAT32` fields but ``barrier`` are rounded to before float32: 2^-20
#: (9.5e-7 m, rad, m/s, rad/s, or quaternion units). The rounding, at most 4.8e-7, is 1/2000 of the
#: 1 mm the evaluation resolves, and below the 5e-7 of the command CSV's velocities
#: (:data:`armstone.io.commands_csv.VELOCITY_FORMAT`), which is what a robot is handed. Float32 alone
#: keeps 0.06-0.24 um below 4 m, but those low bits are noise that no compressor shrinks; on the
#: grid they are zeros: bowtie layer 0's trace 17.6 -> 11.0 MB (commands 5.3 -> 2.9 MB, nozzle pose
#: 3.2 -> 1.9 MB, joints 2.9 -> 1.8 MB). A power of two, so the grid values are exact in float32 below
#: 16 (every field here: poses within metres of the origin, velocities under 1 m/s). ``barrier``
#: keeps float32 alone: its sign near zero is what it says.
GRID = 2.0 ** -20
GRIDDED = tuple(name for name in FLOAT32 if name != "barrier")
#: Format /7 stores a :data:`GRIDDED` field ``f`` whose float32 values are all on the grid (finite; checked
#: when written, :func:`armstone.io.grid_delta.grid_delta`) as the member ``f.grid_delta``, int32, the
#: differences along time of its grid steps (the first row the steps themselves), beside
#: ``f.negative_zero``, int64, the flat indices (C order) of its ``-0.0`` values, with the grid itself in
#: the member ``grid_step`` (float64); ``f = cumsum(f.grid_delta, axis=0) * grid_step`` in float32, those
#: indices set to ``-0.0``. A field that is not on the grid (``nozzle_speed_plan`` when not recorded, NaN;
#: regions' ``inf`` when there were none) keeps its float32 member ``f``, as do ``barrier``, ``t_s``,
#: ``s_m`` (float64), the bools and the ints.
DELTA_SUFFIX = ".grid_delta"
NEGATIVE_ZERO_SUFFIX = ".negative_zero"


def stored_values(name: str, a: np.ndarray) -> np.ndarray:
    """Field ``name``'s values as ``trace.npz`` stores them: float32, on :data:`GRID` if it is
    :data:`GRIDDED`; other fields unchanged. Any shape."""
    if name not in FLOAT32:
        return np.asarray(a)
    a = np.asarray(a, dtype=np.float64)
    if name in GRIDDED:
        a = np.round(a / GRID) * GRID
    return a.astype(np.float32)

#: Array fields and their trailing shapes (``None`` is the barrier count, known per trace).
_ARRAYS: dict[str, tuple[int | None, ...]] = {
    "t_s": (),
    "s_m": (),
    "base_true": (3,),
    "base_est": (3,),
    "base_ref": (3,),
    "region_r_minus": (3,),
    "region_r_plus": (3,),
    "base_vel_true": (3,),
    "q": (6,),
    "u_cmd": (9,),
    "ee_ref": (7,),
    "ee_true": (7,),
    "extruding": (),
    "barrier": (None,),
    "mpc_update": (),
    "solve_time_s": (),
    "iterations": (),
    "nozzle_speed_plan": (2,),
}


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)``. Any shape."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


@dataclass
class SimTrace(LayerFile):
    """One layer of closed-loop simulation sampled at the policy rate.

    Attributes
    ----------
    layer : int
        Layer index, 0-based.
    t_s : ndarray, shape (n,)
        Simulation time from the layer start, s.
    s_m : ndarray, shape (n,)
        Arc length along the layer's print path of the reference at ``t_s``, m.
    base_true : ndarray, shape (n, 3)
        True base pose ``(x, y, yaw)`` in the world, m and rad (what the evaluation sees).
    base_est : ndarray, shape (n, 3)
        Localisation estimate of the base pose (what the controller sees).
    base_ref : ndarray, shape (n, 3)
        The planned base reference at ``t_s``.
    region_r_minus, region_r_plus : ndarray, shape (n, 3)
        Feasible-region bounds ``(x, y, yaw)`` at ``t_s`` (paper Eq. 7, one per side): the region
        is ``-r_minus <= base_true - base_ref <= r_plus`` per axis (in the region frame), m, m,
        rad; ``inf`` when the simulation had no regions; equal for a symmetric region.
    base_vel_true : ndarray, shape (n, 3)
        Base velocity actually rendered ``(v_x, v_y, omega)`` in the base frame (after the base
        controller and the friction model), m/s and rad/s.
    q : ndarray, shape (n, 6)
        Arm joint positions (true; the joint encoders), rad.
    u_cmd : ndarray, shape (n, 9)
        Commanded input ``(v_x, v_y, omega, qd_1 .. qd_6)``, base frame, m/s and rad/s.
    ee_ref : ndarray, shape (n, 7)
        Reference nozzle pose ``(x, y, z, qw, qx, qy, qz)`` in the world.
    ee_true : ndarray, shape (n, 7)
        True nozzle pose in the world, with every plant error source (sag, jitter) included.
    extruding : ndarray of bool, shape (n,)
        Material flows at this sample (the reference's flag).
    barrier : ndarray, shape (n, k)
        The controller's barrier values at the last solve (names in ``barrier_names``).
    barrier_names : list of str
        Name of each column of ``barrier``.
    mpc_update : ndarray of bool, shape (n,)
        A new MPC solve was made at this sample.
    solve_time_s : ndarray, shape (n,)
        Wall time of the solve made at this sample, s; NaN where ``mpc_update`` is False, and
        everywhere when the trace was read without its timings file.
    iterations : ndarray of int, shape (n,)
        Solver iterations of the solve made at this sample; 0 where ``mpc_update`` is False.
    nozzle_speed_plan : ndarray, shape (n, 2)
        The nozzle's speed in the x-y plane that the policy in force at this sample plans an
        extruder dead time ahead and a tick after that, m/s (the MPC's nominal trajectory,
        :mod:`armstone.control.planned_speed`); NaN where not recorded (default: everywhere).
    meta : dict
        JSON-able facts: ``mode``, ``localisation``, ``seed``, ``status`` (``"complete"`` or
        ``"diverged"``), ``message`` (what diverged), ``wall_time_s`` and ``cpu_time_s`` (the
        simulation's wall and CPU time, s: from the timings file), rates.
    """

    FILE = "trace.npz"
    WHAT = "the simulated trace"
    #: Beside :attr:`FILE`: the wall-clock fields (a timings file: it differs from run to run).
    TIMINGS_FILE = "timings.npz"

    layer: int
    t_s: np.ndarray
    s_m: np.ndarray
    base_true: np.ndarray
    base_est: np.ndarray
    base_ref: np.ndarray
    region_r_minus: np.ndarray
    region_r_plus: np.ndarray
    base_vel_true: np.ndarray
    q: np.ndarray
    u_cmd: np.ndarray
    ee_ref: np.ndarray
    ee_true: np.ndarray
    extruding: np.ndarray
    barrier: np.ndarray
    barrier_names: list[str]
    mpc_update: np.ndarray
    solve_time_s: np.ndarray
    iterations: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    #: Last, after ``meta``: added in format /5, so positional construction of /4 traces still works.
    nozzle_speed_plan: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(np.asarray(self.t_s))
        if self.nozzle_speed_plan is None:
            self.nozzle_speed_plan = np.full((n, 2), np.nan)
        for name, tail in _ARRAYS.items():
            arr = np.asarray(getattr(self, name))
            if name == "barrier":
                tail = (len(self.barrier_names),)
                if arr.size == 0:
                    arr = arr.reshape((n,) + tail)
            if arr.shape != (n,) + tail:
                raise ValueError(f"SimTrace.{name} must have shape {(n,) + tail}, got {arr.shape}")
            setattr(self, name, arr)
        self.extruding = self.extruding.astype(bool)
        self.mpc_update = self.mpc_update.astype(bool)
        self.iterations = self.iterations.astype(np.int64)
        self.barrier_names = list(self.barrier_names)

    # ------------------------------------------------------------------ derived quantities
    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def duration_s(self) -> float:
        """Simulated time covered, s (0 for an empty trace)."""
        return float(self.t_s[-1] - self.t_s[0]) if len(self) else 0.0

    def ee_error_m(self) -> np.ndarray:
        """Translational end-effector error ``|p_true - p_ref|`` per sample, m. Shape (n,)."""
        return np.linalg.norm(self.ee_true[:, :3] - self.ee_ref[:, :3], axis=1)

    def base_deviation(self, frame: str | None = None) -> np.ndarray:
        """``base_true - base_ref`` per axis (yaw wrapped), signed, shape (n, 3), m, m, rad.

        ``frame`` is where x and y are measured: ``"world"`` axes, or the ``"reference"`` base
        pose's own axes; default: ``meta["region_frame"]`` (the MPC's), else world.
        """
        frame = frame or self.meta.get("region_frame", "world")
        d = self.base_true - self.base_ref
        d[:, 2] = wrap_angle(d[:, 2])
        if frame == "reference":
            c, s = np.cos(self.base_ref[:, 2]), np.sin(self.base_ref[:, 2])
            d[:, 0], d[:, 1] = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        elif frame != "world":
            raise ValueError(f"frame is 'world' or 'reference', got {frame!r}")
        return d

    def outside_region(self, frame: str | None = None) -> np.ndarray:
        """Samples where the true base is outside its feasible region on any axis. Shape (n,).

        Outside means ``d > r_plus`` or ``-d > r_minus`` with ``d`` = :meth:`base_deviation`.
        """
        d = self.base_deviation(frame)
        return np.any((d > self.region_r_plus) | (-d > self.region_r_minus), axis=1)

    def localisation_error(self) -> np.ndarray:
        """``base_est - base_true`` (yaw wrapped), shape (n, 3)."""
        d = self.base_est - self.base_true
        d[:, 2] = wrap_angle(d[:, 2])
        return d

    # ------------------------------------------------------------------ persistence
    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every result field as a numpy array as stored (:func:`stored_values`; meta and barrier
        names as JSON strings), without the wall-clock ones (:meth:`timing_arrays`); the file holds
        them so, its on-grid fields as steps (:meth:`file_arrays`)."""
        out = {name: stored_values(name, getattr(self, name)) for name in _ARRAYS if name not in WALL_CLOCK}
        out["layer"] = np.asarray(self.layer, dtype=np.int64)
        out["barrier_names"] = np.asarray(json.dumps(self.barrier_names))
        meta = {k: v for k, v in self.meta.items() if k not in TIMING_META}
        out["meta"] = np.asarray(json.dumps(meta, sort_keys=True))
        out["format"] = np.asarray(FORMAT)
        return out

    def file_arrays(self) -> dict[str, np.ndarray]:
        """The members of ``trace.npz``: :meth:`to_arrays` with each :data:`GRIDDED` field that is on
        the grid as its steps' differences and its ``-0.0`` indices (see :data:`DELTA_SUFFIX`)."""
        out: dict[str, np.ndarray] = {}
        for name, a in self.to_arrays().items():
            coded = grid_delta(a, GRID) if name in GRIDDED else None
            if coded is None:
                out[name] = a
            else:
                out[name + DELTA_SUFFIX], out[name + NEGATIVE_ZERO_SUFFIX] = coded
        out["grid_step"] = np.asarray(GRID, dtype=np.float64)
        return out

    def as_stored(self) -> SimTrace:
        """A copy with the :data:`FLOAT32` fields rounded as stored (:func:`stored_values`, held as
        float64): what :meth:`load` gives back from the file :meth:`save` writes."""
        return replace(self, **{name: stored_values(name, getattr(self, name)).astype(np.float64)
                                for name in FLOAT32})

    def timing_arrays(self) -> dict[str, np.ndarray]:
        """The wall-clock fields: each solve's time and the layer's wall and CPU time, s."""
        out = {name: np.asarray(getattr(self, name)) for name in WALL_CLOCK}
        for key in TIMING_META:
            out[key] = np.asarray(float(self.meta.get(key, np.nan)))
        out["format"] = np.asarray(TIMINGS_FORMAT)
        return out

    def save(self, path: str | Path, timings_path: str | Path | None = None) -> Path:
        """Write ``trace.npz`` (:meth:`file_arrays`: the :data:`FLOAT32` fields in float32, those on
        the grid as int32 step differences; deflated at level 1, tables column by column,
        :func:`armstone.io.artifact_files.save_npz_deflate`: a bowtie layer's trace is 13.0 MB written
        in 0.6-0.8 s of CPU and read in 0.3 s; 11.0 MB in 15-18 s and 0.9-1.1 s at format /6, LZMA;
        24.0 MB at /5, deflated and off the grid), and the wall-clock fields to ``timings_path``
        (left out when it is None; deflated the same way: 0.20 MB a bowtie layer, the solve times NaN
        between solves; 1.39 MB uncompressed before format /6, 0.13 MB as LZMA for 0.5-0.8 s of CPU
        against 0.01 s)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as f:
            save_npz_deflate(f, self.file_arrays())
        if timings_path is not None:
            with Path(timings_path).open("wb") as f:
                save_npz_deflate(f, self.timing_arrays())
        return path

    @classmethod
    def load_layer(cls, directory: str | Path, layer: int) -> SimTrace:
        """Layer ``layer`` of a simulation's folder, with its wall-clock fields when they are there."""
        path = cls.layer_path(directory, layer)
        if not path.is_file():
            return super().load_layer(directory, layer)  # the error naming the artifact
        timings = path.with_name(cls.TIMINGS_FILE)
        return cls.load(path, timings if timings.is_file() else None)

    @classmethod
    def load_meta(cls, directory: str | Path, layer: int) -> dict[str, Any]:
        """The ``meta`` of a layer's trace without its arrays (the wall-clock entries left out)."""
        path = cls.layer_path(directory, layer)
        if not path.is_file():
            return super().load_layer(directory, layer).meta  # the error naming the artifact
        with open_npz(path, cls.WHAT) as data:
            return json.loads(str(data["meta"]))

    @classmethod
    def load(cls, path: str | Path, timings_path: str | Path | None = None) -> SimTrace:
        """Read a file written by :meth:`save`, with the wall-clock fields from ``timings_path``
        (NaN without it). A ``trace/2`` file carries them itself; a ``trace/1`` file's symmetric
        ``region_r`` becomes both bounds.

        Raises
        ------
        ValueError
            If the file is of another format.
        """
        with open_npz(Path(path), cls.WHAT) as data:
            fmt = str(data["format"]) if "format" in data.files else None
            if fmt not in (FORMAT, _FORMAT_V6, _FORMAT_V5, _FORMAT_V4, _FORMAT_V3, _FORMAT_V2, _FORMAT_V1):
                raise ValueError(f"{path}: expected format {FORMAT!r}, got {fmt!r}")
            if fmt == _FORMAT_V1:
                kwargs: dict[str, Any] = {name: data[name] for name in _ARRAYS
                                          if not name.startswith("region_r_") and name in data.files}
                kwargs["region_r_minus"], kwargs["region_r_plus"] = data["region_r"], data["region_r"]
            else:
                kwargs = {name: data[name] for name in _ARRAYS if name in data.files}
            if fmt == FORMAT:
                for name in GRIDDED:
                    if name + DELTA_SUFFIX in data.files:
                        kwargs[name] = from_grid_delta(data[name + DELTA_SUFFIX], data[name + NEGATIVE_ZERO_SUFFIX],
                                                       float(data["grid_step"]))
            kwargs["layer"] = int(data["layer"])
            kwargs["barrier_names"] = json.loads(str(data["barrier_names"]))
            kwargs["meta"] = json.loads(str(data["meta"]))
        for name in FLOAT32:
            if name in kwargs:
                kwargs[name] = np.asarray(kwargs[name], dtype=np.float64)
        n = len(kwargs["t_s"])
        for name in WALL_CLOCK:
            kwargs.setdefault(name, np.full(n, np.nan))
        if fmt in (FORMAT, _FORMAT_V6, _FORMAT_V5, _FORMAT_V4, _FORMAT_V3):
            if timings_path is not None and Path(timings_path).is_file():
                with open_npz(Path(timings_path), cls.WHAT) as tim:
                    if str(tim["format"]) != TIMINGS_FORMAT:
                        raise ValueError(f"{timings_path}: expected format {TIMINGS_FORMAT!r}, got {str(tim['format'])!r}")
                    for name in WALL_CLOCK:
                        kwargs[name] = tim[name]
                    for key in TIMING_META:
                        if key in tim.files and np.isfinite(tim[key]):
                            kwargs["meta"][key] = float(tim[key])
        return cls(**kwargs)

    @classmethod
    def field_names(cls) -> list[str]:
        """Names of every field, in order."""
        return [f.name for f in fields(cls)]
