"""Settings of the whole-body MPC (the robot limits it respects: :mod:`armstone.control.limits`).

:class:`MPCSettings` is what the controller reads and the one definition of each tunable (default,
unit, bounds, provenance); the pipeline's ``mpc:`` block (``armstone.stages.mpc_config``) is derived
from it.
"""

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, get_args

from armstone.settings import check_settings, setting

if TYPE_CHECKING:
    import numpy as np

BaseMode = Literal["quadratic", "barrier", "hybrid"]
SolverName = Literal["banded", "riccati", "qp"]
KernelsName = Literal["numba", "numpy"]
RegionFrame = Literal["world", "reference"]
RegionForm = Literal["two_sided", "abs"]
DelayCompensation = Literal["none", "predict"]


#: Q_b of each mode when ``base_weights`` is left out (paper Sec. VI-A).
DEFAULT_BASE_WEIGHT = {"quadratic": 20.0, "barrier": 0.0, "hybrid": 2.0}


@dataclass(frozen=True)
class MPCSettings:
    """Whole-body MPC (paper Sec. III-B, IV-B, V).

    Every field is a :func:`armstone.settings.setting`: its default, unit, bounds and where the
    number comes from are written here once; the pipeline's ``mpc:`` block
    (``armstone.stages.mpc_config.MPCConfig``) is derived from it.
    """

    mode: BaseMode = setting(
        "hybrid",
        doc="how the base reference enters the cost: quadratic C_b (Eq. 6), barrier B_b (Eq. 8) "
        "or hybrid (both) (paper Sec. IV-B; hybrid is the mode the paper printed with, Sec. VI-A)",
    )
    horizon_s: float = setting(4.0, unit="s", gt=0, doc="prediction horizon T, s (paper Sec. III-B)")
    n_intervals: int = setting(
        30,
        ge=2,
        doc="shooting intervals over the horizon (chosen here by benchmarks/bench_mpc.py: 30 "
        "geometrically growing intervals track as well as 120 uniform ones at a quarter of the cost)",
    )
    dt_first_s: float | None = setting(
        1.0 / 30.0,
        unit="s",
        gt=0,
        doc="length of the first interval, s; the rest grow geometrically to fill the horizon; "
        "null = uniform (chosen here: the MPC update period, 1/30 s, since the policy is applied "
        "over about that long before the next update replaces it)",
    )
    ee_position_weight: float = setting(250.0, ge=0, doc="Q_ee on the nozzle position error, 1/m^2 (paper Sec. V)")
    ee_roll_pitch_weight: float = setting(
        100.0, ge=0, doc="Q_ee on the quaternion error about the nozzle's x and y axes (paper Sec. V)"
    )
    ee_yaw_weight: float = setting(0.0, ge=0, doc="Q_ee on the rotation about the nozzle axis (paper Sec. V: 0, free)")
    base_input_weight: float = setting(10.0, gt=0, doc="R on each of v_x, v_y (s^2/m^2) and omega (s^2/rad^2) (paper Sec. V)")
    arm_velocity_weight: float = setting(0.1, gt=0, doc="R on each joint velocity, s^2/rad^2 (paper Sec. V)")
    barrier_mu: float = setting(5e-3, gt=0, doc="mu of the relaxed log barrier, Eq. 4 (paper Sec. III-B)")
    barrier_delta: float = setting(1e-4, gt=0, doc="delta of the relaxed log barrier, Eq. 4 (paper Sec. III-B)")
    base_weights: tuple[float, float, float] | None = setting(
        None,
        ge=0,
        doc="Q_b on the base error (x 1/m^2, y 1/m^2, yaw 1/rad^2); null = the paper's value for "
        "the mode: 20 in quadratic, 2 in hybrid (Sec. VI-A); unused in barrier mode",
    )
    region_sigma: float = setting(25.0, gt=0, doc="sigma of Eq. 8, 1/m and 1/rad (paper Sec. IV-B)")
    region_form: RegionForm = setting(
        "two_sided",
        doc="'abs': Eq. 8 as written, one margin sigma (r - |e|) per axis, for symmetric regions only "
        "(regions.shape: symmetric); 'two_sided': the region -r_minus <= e <= r_plus as two margins "
        "sigma (r_plus - e) and sigma (r_minus + e), Eq. 8's region when r_minus = r_plus (chosen here: "
        "|e| has a kink where the base sits in hybrid mode, and Gauss-Newton steps chatter across it)",
    )
    region_frame: RegionFrame = setting(
        "world",
        doc="frame of the regions' r_x, r_y: world axes as Eq. 7 perturbs them (and as "
        "armstone.plan.regions computes them), or the reference base pose's own axes",
    )
    solver: SolverName = setting(
        "banded",
        doc="solver of each Gauss-Newton step: 'banded' (one banded Cholesky, gains from its "
        "factor), 'riccati' (the SLQ/iLQR recursion, Python loop over nodes), 'qp' (sparse QP through "
        "qpsolvers); all give the same step (chosen here: banded is the fastest, benchmarks/bench_mpc.py)",
    )
    qp_backend: str = setting("clarabel", doc="qpsolvers backend when solver is 'qp' (the issue's default)")
    kernels: KernelsName = setting(
        "numba", doc="kinematics, rollout, linearisation and the banded solver's assembly and gains in "
        "compiled numba kernels, or in numpy (the tested reference; both agree to 1e-9) (chosen here: numba, "
        "issue 16: an update's numpy call overhead was 82 % of its time, benchmarks/bench_mpc.py)")
    update_iterations: int = setting(
        1, ge=1, doc="Gauss-Newton iterations per update (chosen here: 1, real-time iteration from the warm start)"
    )
    reset_iterations: int = setting(
        30, ge=1, doc="iterations of the first update after a reset, from rest (chosen here: converges a "
        "cold start onto the path)"
    )
    line_search: bool = setting(
        False,
        doc="backtrack on the true cost in warm-started updates too (cold starts always do) (chosen "
        "here: off; the full step was accepted in every update of the closed-loop tests and the check costs "
        "an extra forward kinematics pass per update)",
    )
    line_search_min_step: float = setting(0.125, gt=0, le=1, doc="smallest step length tried (chosen here)")
    armijo_c: float = setting(1e-4, gt=0, lt=1, doc="sufficient-decrease constant (Nocedal and Wright's usual 1e-4)")
    step_tolerance: float = setting(
        1e-6, gt=0, doc="stop iterating when the largest input change is below this, m/s or rad/s (chosen here)"
    )
    max_ee_error_m: float = setting(
        0.1,
        unit="m",
        gt=0,
        doc="stop (ControlDiverged 'tracking') when the optimised plan keeps the nozzle farther than "
        "this from its reference over the whole tracking window, m (chosen here: the 0.1 m bound of the "
        "paper's SLAM runs, Fig. 9)",
    )
    tracking_window_s: float = setting(
        1.0, unit="s", ge=0, doc="start of the horizon over which max_ee_error_m is checked, s (chosen here)"
    )
    max_cost: float = setting(1e8, gt=0, doc="stop (ControlDiverged 'solve') above this optimised cost (chosen here)")
    delay_compensation: DelayCompensation = setting(
        "predict",
        doc="'predict': solve from the state predicted where the next command acts, replaying the "
        "commands already sent over the simulation's delays (delay: block), and evaluate the policy shifted "
        "by the actuation delay (Nav2 MPPI's and OCS2 MRT's pattern); 'none': act on the delayed readings "
        "as if they were current (chosen here: predict; without it the loop diverges at about 60 ms, "
        "sweeps/latency.yaml)",
    )
    print_clearance: bool = setting(
        True,
        doc="keep the nozzle tip print_clearance_m above the printed structure (the layers up to the one being "
        "printed, as the printed-volume model lays them) by a relaxed barrier, armstone.control.print_clearance "
        "(issue 17: the paper's layer 4 shows the robot digging into the print, Sec. VI-A)",
    )
    print_clearance_m: float = setting(
        0.006,
        unit="m",
        ge=0,
        doc="clearance the barrier keeps between the nozzle tip and the print's top, m (chosen here: what the "
        "MPC's kinematic model does not see of the true nozzle: the arm's sag at full stretch, about 4 mm "
        "(paper Sec. V; armstone.sim.plant_settings.ArmSag), and the xArm's jitter, up to about 2 mm; on "
        "pipelines/smoke.yaml the true nozzle came 5.6 mm below its path at worst, 10 mm lift, 4.36 mm least clearance)",
    )
    print_clearance_activation_m: float = setting(
        0.003,
        unit="m",
        gt=0,
        doc="the barrier acts only within this distance above print_clearance_m, m (chosen here: with the "
        "paper's 1 cm lift a nozzle on its path has 10 - 6 = 4 mm of margin, so tracking is left alone until "
        "the plan dips 1 mm below the path)",
    )
    print_clearance_mu: float = setting(
        5e-3,
        gt=0,
        doc="mu of the clearance barrier (Eq. 4's family; chosen here: the paper's mu of the joint limits, "
        "Sec. III-B; with Q_ee = 250 a plan holds about 1.3 mm of margin against a path 3 mm inside the clearance)",
    )
    print_height_cell_m: float = setting(
        0.005,
        unit="m",
        gt=0,
        doc="cell of the print's height map, m (chosen here: below the 6 mm bead, so the map's bilinear ramp at "
        "a bead's edge is one cell wide)",
    )

    def __post_init__(self) -> None:
        check_settings(self)
        if self.dt_first_s is not None and self.dt_first_s * self.n_intervals > self.horizon_s * (1 + 1e-12):
            raise ValueError(
                f"dt_first_s = {self.dt_first_s} s times n_intervals = {self.n_intervals} exceeds horizon_s = "
                f"{self.horizon_s} s: the intervals only grow from the first one"
            )
        for name, allowed in (("mode", BaseMode), ("region_form", RegionForm), ("region_frame", RegionFrame),
                              ("solver", SolverName), ("kernels", KernelsName),
                              ("delay_compensation", DelayCompensation)):
            if getattr(self, name) not in get_args(allowed):
                raise ValueError(f"unknown {name} {getattr(self, name)!r}: one of {', '.join(get_args(allowed))}")
        if self.print_clearance_activation_m <= self.barrier_delta:
            raise ValueError(f"print_clearance_activation_m = {self.print_clearance_activation_m} m must exceed "
                             f"barrier_delta = {self.barrier_delta} (the clipped barrier hands over on its log branch)")
        if self.base_weights is not None and len(self.base_weights) != 3:
            raise ValueError("base_weights has three entries (x, y, yaw)")

    @property
    def w_base(self) -> tuple[float, float, float]:
        """Q_b's diagonal (x, y, yaw): ``base_weights``, else the mode's paper value (Sec. VI-A)."""
        if self.base_weights is not None:
            return tuple(float(w) for w in self.base_weights)
        return (DEFAULT_BASE_WEIGHT[self.mode],) * 3

    def interval_lengths(self) -> "np.ndarray":
        """Lengths of the shooting intervals, s, shape (n_intervals,), summing to ``horizon_s``."""
        import numpy as np  # here, not at the top: the ``mpc:`` config loads without numpy (a warm no-op)

        N, T = self.n_intervals, self.horizon_s
        if self.dt_first_s is None or abs(self.dt_first_s * N - T) < 1e-12 * T:
            return np.full(N, T / N)
        # dt_k = dt_first * rho^k with sum = T: bisect on rho > 1 (the sum grows with rho)
        lo, hi = 1.0, 2.0
        while self.dt_first_s * np.sum(hi ** np.arange(N)) < T:
            hi *= 2.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.dt_first_s * np.sum(mid ** np.arange(N)) < T:
                lo = mid
            else:
                hi = mid
        dts = self.dt_first_s * (0.5 * (lo + hi)) ** np.arange(N)
        return dts * (T / dts.sum())

    @property
    def uses_base_quadratic(self) -> bool:
        return self.mode in ("quadratic", "hybrid")

    @property
    def uses_base_regions(self) -> bool:
        return self.mode in ("barrier", "hybrid")
