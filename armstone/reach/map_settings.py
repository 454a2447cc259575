"""The irm stage's tunables (:class:`MapSettings`), apart from the map build so the stage's config loads
without the kinematics."""

import math
from dataclasses import dataclass

from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class MapSettings:
    """Settings of the map build, each documented below; the ``irm`` stage's config is derived from them."""

    resolution_m: float = setting(0.025, unit="m", gt=0,
            doc='voxel edge, m (the issue: anchors use 5 cm, aim for 2.5)')
    z_min_m: float = setting(0.0, unit="m",
            doc='bottom of the grid above the floor, m (chosen here: the floor, below which nothing is printed)')
    n_directions_all: int = setting(32, ge=1, doc="nozzle directions of the 'all' set (Fibonacci sphere)")
    n_directions_print: int = setting(25, ge=1, doc="nozzle directions of the 'print' set (Fibonacci cap)")
    n_yaw: int = setting(8, ge=1, le=64, doc='yaws about the nozzle per direction')
    cone_half_angle_rad: float = setting(math.radians(15.0), unit="rad", ge=0, lt=math.pi / 2,
            doc='the print set: nozzle within this of -z, rad (chosen here: the task is exactly -z, Sec. VI; RI '
                'then measures the tilt margin)')
    forward_samples: int = setting(150_000, ge=1, doc='joint-space samples that seed the IK')
    seeds_per_target: int = setting(6, ge=1, doc='IK seeds per (cell, direction): nearest forward samples')
    random_seeds_per_target: int = setting(6, ge=0,
            doc='further IK seeds per target drawn uniformly in the joint limits (chosen here: finds branches no '
                'nearby sample shows)')
    seed_axis_weight_m: float = setting(0.1, unit="m", gt=0,
            doc='seed distance: metres per unit of nozzle-axis difference (chosen here: 0.5 rad of tilt ~ 5 cm)')
    seed_pool_factor: int = setting(4, ge=1,
            doc='nearest forward samples looked at per nearest seed kept (chosen here: 4 x 6 = 24 nearest usually '
                'hold every IK branch of a target)')
    seed_spread_rad: float = setting(0.5, unit="rad", ge=0,
            doc='nearest seeds are taken from distinct branches first: they must differ by more than this in a '
                "joint other than the last, rad (chosen here: as NozzleIK's library seeds; the nearest samples "
                'alone are mostly one branch, and beside the base that branch often hits it)')
    shared_seeds: int = setting(4, ge=0,
            doc='further IK seeds per target still short of a base-safe solution: branches found for the other '
                'directions of its cell (chosen here: a rare branch, such as the flipped shoulder that clears the '
                'base, found for one direction is then tried for all; 4 halves the targets where the map misses a '
                'solution)')
    max_solutions: int = setting(8, ge=1, doc='distinct IK solutions kept per target for the base check')
    ik_max_iters: int = setting(40, ge=1, doc='DLS steps per seed')
    ik_pos_tol_m: float = setting(1e-4, unit="m", gt=0, doc='IK position tolerance, m (as NozzleIK)')
    ik_axis_tol_rad: float = setting(1e-3, unit="rad", gt=0, doc='IK nozzle-axis tolerance, rad (as NozzleIK)')
    ik_damping: float = setting(0.02, gt=0, doc='damping of the least-squares step')
    ik_max_step_rad: float = setting(0.5, unit="rad", gt=0, doc='largest joint change of one step, rad')
    proxy_segments: int = setting(1, ge=1, doc='capsules per convex part')
    collision_margin_m: float = setting(0.0, unit="m", ge=0, doc='extra clearance in collision checks, m')
    exact_collisions: bool = setting(True,
            doc="settle every contact the capsule proxies report with coal on the convex parts, as placo's own "
                'check does (chosen here: the proxies alone are conservative, ~4 % false contacts on random '
                'configurations and far more beside the base, which lowered RI there; off: proxies only, a few '
                'seconds faster)')
    chunks: int = setting(12, ge=1, doc='pieces of work for the process pool (layers interleaved)')
    seed: int = setting(0, doc='seed of the forward samples')
    memory_limit_bytes: int | None = None  # not a config key: the machine's memory when None

    def __post_init__(self) -> None:
        check_settings(self)
