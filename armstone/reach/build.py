"""Build the reachability map of a robot model (see :mod:`armstone.reach.layers` for the method).

The map is a voxel grid in the arm base frame (``RobotModel.arm_base_link``), z up along joint 1,
from the floor (``z_min_m`` in the base frame) to the top of the arm's reach. A voxel's RI, for
each orientation set, is the fraction of its (direction, yaw) samples with an IK solution within
joint limits and free of self-collision (arm links, nozzle, root link and base box: capsule
proxies of the convex hulls prefilter, and with ``exact_collisions`` coal settles every contact
they report on the hulls themselves, as placo's check does). The sample position is the
canonical point ``(r_k, 0, z)`` turned to the voxel's azimuth, which lies inside the voxel
(``|r_k - rho| <= res / 2``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from armstone.errors import InputError
from armstone.reach.layers import ChunkJob, chunk_targets, run_chunk
from armstone.reach.map import ReachabilityMap, branch_set
from armstone.reach.map_settings import MapSettings
from armstone.reach.orientations import fibonacci_cap, fibonacci_sphere
from armstone.robot.branch_names import BRANCH_NAMES

if TYPE_CHECKING:
    from armstone.robot.model import RobotModel

MapFn = Callable[[Callable[[Any], Any], Iterable[Any]], Iterable[Any]]


def _mem_available() -> int:
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 8 << 30


def check_symmetry(model: RobotModel, kin) -> float:
    """The builder's assumptions about the arm; returns the yaw sign of the last joint.

    Raises
    ------
    InputError
        If joint 1 is not the arm frame's z axis, the mount tilts it off vertical, or the nozzle
        axis is not the last joint's axis.
    """
    O = kin.joint_origins[0]
    axis1 = O[:3, :3] @ kin.joint_axes[0]
    if np.linalg.norm(O[:2, 3]) > 1e-9 or abs(abs(axis1[2]) - 1.0) > 1e-9:
        raise InputError(
            "the map builder turns the arm about joint 1, which must be the arm base frame's z axis; "
            f"this arm's joint 1 is at {O[:3, 3].round(4).tolist()} along {axis1.round(4).tolist()}",
            key="arm.base_link",
        )
    if abs(model.base2arm[2, 2] - 1.0) > 1e-9:
        raise InputError("the mount must keep joint 1 vertical (roll = pitch = 0) for the print set",
                         key="mount.rpy_rad")
    a = kin.joint_axes[-1]
    z_tip, p_tip = kin.tip[:3, 2], kin.tip[:3, 3]
    s = float(z_tip @ a)
    if abs(abs(s) - 1.0) > 1e-9 or np.linalg.norm(p_tip - (p_tip @ a) * a) > 1e-9:
        raise InputError(
            "yaw about the nozzle must be the last joint's rotation: the nozzle axis has to lie on the "
            "last joint's axis", key="tool.xyz_m",
        )
    return float(np.sign(s))


def _grid(model: RobotModel, kin, s: MapSettings) -> dict[str, Any]:
    res = s.resolution_m
    o = [kin.joint_origins[i][:3, 3] for i in range(kin.n)]
    shoulder = kin.joint_origins[0][:3, 3] + kin.joint_origins[0][:3, :3] @ o[1] if kin.n > 1 else o[0]
    reach = sum(np.linalg.norm(v) for v in o[2:]) + np.linalg.norm(kin.tip[:3, 3])
    rho_s, z_s = float(np.hypot(shoulder[0], shoulder[1])), float(shoulder[2])
    half = int(math.ceil((rho_s + reach) / res))
    centres = (np.arange(2 * half + 1) - half) * res
    z_floor = s.z_min_m - float(model.base2arm[2, 3])
    nz = int(math.ceil((z_s + reach - z_floor) / res))
    z_centres = z_floor + (np.arange(nz) + 0.5) * res
    nr = int(math.ceil(math.sqrt(2) * half)) + 2
    r = np.arange(nr) * res
    valid = np.hypot(np.abs(r[:, None] - rho_s), z_centres[None, :] - z_s) <= reach
    return {"x": centres, "y": centres.copy(), "z": z_centres, "valid": valid, "reach_m": reach,
            "shoulder": (rho_s, z_s)}


def _static_geometry(caps) -> dict[str, Any]:
    R, t = caps.arm2box[:3, :3], caps.arm2box[:3, 3]
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = (signs * caps.box_half) @ R.T + t
    poly = corners[corners[:, 2] <= corners[:, 2].min() + 1e-9][:, :2]
    from shapely.geometry import MultiPoint, Point

    rho_box = float(MultiPoint(poly.tolist()).convex_hull.distance(Point(0.0, 0.0)))
    if rho_box > 0:  # the azimuths the box covers, seen from joint 1's axis
        ang = np.arctan2(poly[:, 1], poly[:, 0])
        c = float(np.arctan2(np.mean(np.sin(ang)), np.mean(np.cos(ang))))
        w = float(np.max(np.abs((ang - c + np.pi) % (2 * np.pi) - np.pi)))
        sector = (c, w)
    else:
        sector = (0.0, np.pi)  # the axis is inside the footprint: every azimuth
    return {"static_z": (float(corners[:, 2].min()), float(corners[:, 2].max())), "box_rho_min": rho_box,
            "box_sector": sector}


def _tip_covered(caps, kin) -> bool:
    """Is the nozzle tip inside a nozzle capsule that is checked against the base box?"""
    nozzle = [k for k in caps.box_capsules if caps.frame[k] == kin.n]  # (box-paired nozzle capsules)
    from armstone.robot.distance import segment_segment_distance

    return any(
        segment_segment_distance(caps.a[k], caps.b[k], np.zeros(3), np.zeros(3)) <= caps.radius[k] for k in nozzle
    )


def _forward_seeds(model: RobotModel, kin, caps, s: MapSettings, rng: np.random.Generator):
    """Forward samples turned to azimuth 0, as a KD-tree over (rho, z, w * axis), and their q."""
    from scipy.spatial import cKDTree

    lo, hi = model.q_lower, model.q_upper
    q = rng.uniform(lo, hi, size=(s.forward_samples, kin.n))
    T = kin.fk(q)
    phi = np.arctan2(T[:, 1, 3], T[:, 0, 3])
    q[:, 0] -= phi
    two_pi = 2 * np.pi
    q[:, 0] += np.ceil((lo[0] - q[:, 0]) / two_pi) * two_pi
    keep = q[:, 0] <= hi[0]
    A, B = caps.endpoints(kin.fk_links(q))
    own = caps.moving_pairs[~caps.root_pair_mask()]
    keep &= ~caps.moving_contact(A, B, s.collision_margin_m, own)  # seeds free of contact among the links
    q, T, phi = q[keep], T[keep], phi[keep]
    c, sn = np.cos(-phi), np.sin(-phi)
    z = T[:, :3, 2]
    d = np.stack([c * z[:, 0] - sn * z[:, 1], sn * z[:, 0] + c * z[:, 1], z[:, 2]], axis=1)
    feat = np.column_stack([np.hypot(T[:, 0, 3], T[:, 1, 3]), T[:, 2, 3], s.seed_axis_weight_m * d])
    return cKDTree(feat), q


def diverse_seeds(candidates: np.ndarray, k: int, spread_rad: float) -> np.ndarray:
    """Pick ``k`` seeds per target from its nearest forward samples, preferring distinct branches.

    Candidates are visited nearest first; one is taken when it differs from every seed taken
    so far by more than ``spread_rad`` in some joint other than the last (modulo 2 pi: the last
    joint only turns the nozzle about its axis). Slots still free are then filled with the
    nearest candidates not taken.

    Parameters
    ----------
    candidates : ndarray, shape (t, K, n)
        Per target, forward samples sorted by feature distance.
    k : int
    spread_rad : float

    Returns
    -------
    seeds : ndarray, shape (t, k, n)
    """
    t, K, n = candidates.shape
    k = min(k, K)
    taken = np.zeros((t, K), dtype=bool)
    count = np.zeros(t, dtype=int)
    chosen = np.zeros((t, k, n))
    rows = np.arange(t)
    for j in range(K):
        c = candidates[:, j]
        diff = np.abs((c[:, None, :-1] - chosen[:, :, :-1] + np.pi) % (2 * np.pi) - np.pi).max(axis=2)
        close = np.any((diff <= spread_rad) & (np.arange(k)[None, :] < count[:, None]), axis=1)
        take = ~close & (count < k)
        chosen[rows[take], count[take]] = c[take]
        taken[take, j] = True
        count += take
    for j in range(K):  # fill what is left, nearest first
        take = ~taken[:, j] & (count < k)
        chosen[rows[take], count[take]] = candidates[take, j]
        count += take
    return chosen


def estimate_bytes(n_targets: int, s: MapSettings, n_caps: int, n_joints: int, n_voxels: int) -> int:
    """Peak memory of a build: per-chunk solution arrays (two chunks in flight) plus the grids."""
    seeds = s.seeds_per_target + s.random_seeds_per_target + s.shared_seeds
    per_target = s.max_solutions * (n_joints * 8 + 2 * n_caps * 3 * 4 + 8 + 2) + seeds * n_joints * 8
    frames = s.max_solutions * (n_joints + 1) * 12 * 8  # stored link frames
    return int(2 * (per_target + frames) * n_targets / max(s.chunks, 1) * 2 + n_voxels * 4 * 4
               + s.forward_samples * 200 + n_targets * s.random_seeds_per_target * n_joints * 8)


def build_reachability_map(
    model: RobotModel,
    settings: MapSettings,
    map_fn: MapFn = map,
    progress: Callable[[int], None] | None = None,
) -> ReachabilityMap:
    """Build the RM of ``model`` for the ``all`` and ``print`` orientation sets.

    Parameters
    ----------
    model : RobotModel
    settings : MapSettings
    map_fn : callable
        ``map_fn(fn, items)``: how chunks run (builtin ``map``, or a process pool's map).
    progress : callable, optional
        Called with the number of chunks finished so far... once per chunk.

    Returns
    -------
    ReachabilityMap
        With ``stats`` (voxel count, fraction of voxels with RI > 0, IK counts; saved with the map)
        and ``build_time_s`` (wall time of this build; not saved, so equal inputs give equal files).

    Raises
    ------
    InputError
        Before any work when the arm breaks the builder's assumptions (:func:`check_symmetry`), a
        setting is out of range, or the resolution needs more memory than is available.
    """
    plan = plan_build(model, settings)
    return plan.finish(map_fn(call_task, plan.tasks), progress)


@dataclass
class BuildPlan:
    """A map build split into its pieces of work (:attr:`tasks`, for ``map_fn(call_task, ...)``, in
    any process and order) and the serial gathering of their results (:meth:`finish`).

    The stage runs other work (the agreement check's IK) in the same pool beside these tasks, so
    that neither leaves a core idle at its tail.
    """

    model: Any
    settings: MapSettings
    grid: dict[str, Any]
    dirs: dict[str, np.ndarray]
    n_vox: int
    n_forward: int
    tasks: list[tuple[Callable[[Any], Any], Any]]
    t0: float

    @property
    def reach_m(self) -> float:
        """The arm's reach bound from the shoulder, m (saved as the ``reach_bound_m`` stat)."""
        return float(self.grid["reach_m"])

    def finish(self, results: Iterable[dict[str, Any]], progress: Callable[[int], None] | None = None
               ) -> ReachabilityMap:
        """The map from the results of :attr:`tasks`, in their order."""
        s = self.settings
        ri, counts = _gather(results, self.grid, self.dirs, progress)
        stats = _map_stats(ri, counts, self.dirs, s, self.n_vox, self.n_forward, self.grid["reach_m"])
        origin = np.array([self.grid["x"][0], self.grid["y"][0], self.grid["z"][0]]) - 0.5 * s.resolution_m
        settings_dict = {k: v for k, v in asdict(s).items() if k != "memory_limit_bytes"}
        rm = ReachabilityMap(
            origin_m=origin, resolution_m=s.resolution_m, ri=ri, base2arm=self.model.base2arm.copy(),
            directions=self.dirs, n_yaw=s.n_yaw, settings=settings_dict, stats=stats,
        )
        rm.build_time_s = time.perf_counter() - self.t0  # not saved: the file stays the same for the same inputs
        return rm


def call_task(task: tuple[Callable[[Any], Any], Any]) -> Any:
    """``fn(arg)`` of a task ``(fn, arg)``: one function for a pool's map over mixed work (it pickles)."""
    fn, arg = task
    return fn(arg)


def warm_up(urdf_path: str) -> None:
    """Worker: import what the chunks need and load the URDF's convex parts (cached per process),
    so that a pool started with these tasks does so while the parent plans the build."""
    import armstone.reach.layers  # noqa: F401
    from armstone.robot.hulls import _coal_parts

    _coal_parts(str(urdf_path))


def plan_build(model: RobotModel, settings: MapSettings) -> BuildPlan:
    """The serial part of :func:`build_reachability_map` before the chunks: checks, grid, forward
    samples and their KD tree, the random seeds; the chunks' tasks seed their IK themselves.

    Raises
    ------
    InputError
        As :func:`build_reachability_map`, before any work.
    """
    from armstone.robot.hulls import HullSet
    from armstone.robot.kinematics import ArmKinematics
    from armstone.robot.proxies import CapsuleSet

    t0 = time.perf_counter()
    s = settings
    _check_ranges(s)
    kin = ArmKinematics.from_model(model)
    yaw_sign = check_symmetry(model, kin)
    caps = CapsuleSet.from_model(model, kin, segments=s.proxy_segments)
    hulls = HullSet.from_model(model, kin, caps) if s.exact_collisions else None
    grid = _grid(model, kin, s)
    dirs = {"all": fibonacci_sphere(s.n_directions_all),
            "print": fibonacci_cap(s.n_directions_print, s.cone_half_angle_rad)}
    n_vox = len(grid["x"]) * len(grid["y"]) * len(grid["z"])
    _check_memory(s, grid, n_vox, len(caps.link), kin.n)

    rng = np.random.default_rng(s.seed)
    tree, q_fwd = _forward_seeds(model, kin, caps, s, rng)
    # random seeds per (layer, cell, direction), drawn once for the whole grid: chunking-independent
    random_seeds = {
        w: rng.uniform(model.q_lower, model.q_upper,
                       size=(len(grid["z"]), grid["valid"].shape[0], len(dirs[w]), s.random_seeds_per_target, kin.n))
        for w in dirs
    }
    jobs = _chunk_jobs(model, kin, caps, hulls, yaw_sign, grid, dirs, s, tree, q_fwd, random_seeds)
    return BuildPlan(model=model, settings=s, grid=grid, dirs=dirs, n_vox=n_vox, n_forward=len(q_fwd),
                     tasks=[(seed_and_run_chunk, j) for j in jobs], t0=t0)


def _check_ranges(s: MapSettings) -> None:
    """Refuse the settings the builder cannot work with (before any work)."""
    if not 0 < s.n_yaw <= 64:
        raise InputError(f"n_yaw must be 1..64 (a bit mask per solution), got {s.n_yaw}", key="n_yaw")
    if s.resolution_m <= 0:
        raise InputError("resolution_m must be positive", key="resolution_m")
    if not 0 <= s.cone_half_angle_rad < math.pi / 2:
        raise InputError("cone_half_angle_rad must be in [0, pi/2)", key="cone_half_angle_rad")


def _check_memory(s: MapSettings, grid: dict[str, Any], n_vox: int, n_caps: int, n_joints: int) -> None:
    """Refuse a map that needs more memory than is available (or than ``s.memory_limit_bytes``)."""
    n_targets = int(grid["valid"].sum()) * (s.n_directions_all + s.n_directions_print)
    need = estimate_bytes(n_targets, s, n_caps, n_joints, n_vox)
    limit = s.memory_limit_bytes if s.memory_limit_bytes is not None else _mem_available()
    if need > limit:
        raise InputError(
            f"a map at {s.resolution_m * 100:.2f} cm needs about {need / 2**30:.1f} GiB, more than the "
            f"{limit / 2**30:.1f} GiB available; use a coarser resolution_m or more chunks",
            key="resolution_m",
        )


@dataclass
class SeedingJob:
    """A chunk and what its IK seeds come from (pickled to a worker, which draws them itself)."""

    job: ChunkJob  # its ``seeds`` still empty
    tree: Any  # cKDTree over the forward samples' features
    q_fwd: np.ndarray  # (f, n) their configurations
    random: dict[str, np.ndarray]  # set -> (t, random_seeds_per_target, n) the chunk's random seeds
    seeds_per_target: int
    seed_pool_factor: int
    seed_axis_weight_m: float


def chunk_seeds(sj: SeedingJob) -> dict[str, np.ndarray]:
    """Per set, each target's IK seeds: the nearest forward samples (distinct branches first, see
    :func:`diverse_seeds`), then its random seeds."""
    job, q_fwd = sj.job, sj.q_fwd
    seeds = {}
    for which in job.directions:
        _, pos, axes = chunk_targets(job, which)
        feat = np.column_stack([pos[:, 0], pos[:, 2], sj.seed_axis_weight_m * axes])
        k = min(sj.seeds_per_target * sj.seed_pool_factor, len(q_fwd))
        _, idx = sj.tree.query(feat, k=k) if len(feat) else (None, np.zeros((0, k), int))
        near = diverse_seeds(q_fwd[np.asarray(idx).reshape(len(feat), k)], sj.seeds_per_target, job.seed_spread_rad)
        if which in sj.random:
            near = np.concatenate([near, sj.random[which]], axis=1)
        seeds[which] = near
    return seeds


def seed_and_run_chunk(sj: SeedingJob) -> dict[str, object]:
    """Worker: a chunk's seeds (:func:`chunk_seeds`), then :func:`armstone.reach.layers.run_chunk`."""
    return run_chunk(replace(sj.job, seeds=chunk_seeds(sj)))


def _chunk_jobs(model: RobotModel, kin, caps, hulls, yaw_sign, grid: dict[str, Any], dirs: dict[str, np.ndarray],
                s: MapSettings, tree, q_fwd: np.ndarray, random_seeds: dict[str, np.ndarray]) -> list[SeedingJob]:
    """One job per chunk of z layers, each with what its targets' IK seeds come from: the forward
    samples' tree and the random seeds drawn for the whole grid."""
    stat = _static_geometry(caps)
    layers_all = np.arange(len(grid["z"]))
    n_chunks = max(1, min(s.chunks, len(layers_all)))
    jobs = []
    for c in range(n_chunks):
        job = ChunkJob(
            kin=kin, caps=caps, q_lower=model.q_lower, q_upper=model.q_upper, yaw_sign=yaw_sign,
            layers=[int(j) for j in layers_all[c::n_chunks]], z_centres=grid["z"], x_centres=grid["x"],
            y_centres=grid["y"], resolution_m=s.resolution_m, cell_valid=grid["valid"], directions=dirs,
            seeds={}, n_yaw=s.n_yaw, max_solutions=s.max_solutions,
            ik={"max_iters": s.ik_max_iters, "pos_tol_m": s.ik_pos_tol_m, "axis_tol_rad": s.ik_axis_tol_rad,
                "damping": s.ik_damping, "max_step_rad": s.ik_max_step_rad},
            margin_m=s.collision_margin_m, tip_in_box_collides=_tip_covered(caps, kin), hulls=hulls,
            shared_seeds=s.shared_seeds, seed_spread_rad=s.seed_spread_rad, **stat,
        )
        random = {}
        if s.random_seeds_per_target:
            for which in dirs:
                cell, _, _ = chunk_targets(job, which)
                d = np.tile(np.arange(len(dirs[which])), len(cell) // max(len(dirs[which]), 1))
                random[which] = random_seeds[which][cell[:, 1], cell[:, 0], d]
        jobs.append(SeedingJob(job=job, tree=tree, q_fwd=q_fwd, random=random, seeds_per_target=s.seeds_per_target,
                               seed_pool_factor=s.seed_pool_factor, seed_axis_weight_m=s.seed_axis_weight_m))
    return jobs


_COUNTS = ("n_ik", "n_targets", "n_solved", "n_static_checks", "n_exact")


def _gather(results, grid: dict[str, Any], dirs: dict[str, np.ndarray],
            progress: Callable[[int], None] | None) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """The RI grids (per set, and the print set's per IK branch class as ``print@<class>``, see
    ReachabilityMap.restricted) and the IK counts, from the chunks' results as they come."""
    shape = (len(grid["x"]), len(grid["y"]), len(grid["z"]))
    ri = {w: np.zeros(shape, dtype=np.float32) for w in dirs}
    ri |= {branch_set("print", name): np.zeros(shape, dtype=np.float32) for name in BRANCH_NAMES}
    counts = {f"{w}.{k}": 0 for w in dirs for k in _COUNTS}
    for done, res in enumerate(results, start=1):
        for w in dirs:
            ri[w][:, :, res["layers"]] = np.moveaxis(res[w], 0, -1)
            for k in _COUNTS:
                counts[f"{w}.{k}"] += res[f"{w}.{k}"]
        for c, name in enumerate(BRANCH_NAMES):
            ri[branch_set("print", name)][:, :, res["layers"]] = np.moveaxis(res["print.classes"][c], 0, -1)
        if progress is not None:
            progress(done)
    return ri, counts


def _map_stats(ri: dict[str, np.ndarray], counts: dict[str, int], dirs: dict[str, np.ndarray], s: MapSettings,
               n_vox: int, n_forward: int, reach_m: float) -> dict[str, float]:
    """The map's stats: its size, the forward samples kept, the IK counts and the RI > 0 fractions."""
    stats: dict[str, float] = {
        "voxels": float(n_vox),
        "forward_samples_kept": float(n_forward),
        "reach_bound_m": float(reach_m),
        **{k: float(v) for k, v in counts.items()},
    }
    for w in dirs:
        stats[f"{w}.fraction_ri_positive"] = float(np.mean(ri[w] > 0))
        stats[f"{w}.voxels_ri_positive"] = float(np.count_nonzero(ri[w] > 0))
        stats[f"{w}.orientations_per_voxel"] = float(len(dirs[w]) * s.n_yaw)
    for name in BRANCH_NAMES:
        stats[f"branch.{name}.fraction_ri_positive"] = float(np.mean(ri[branch_set("print", name)] > 0))
    return stats
