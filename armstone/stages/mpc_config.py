"""The ``mpc:`` config block: the whole-body MPC's tunables, units and where each default comes from.

The simulate stage nests it (``mpc: {include: configs/mpc/default.yaml}`` plus a mode file from
``configs/mpc/``) and hands ``to_settings()`` to :class:`armstone.control.WholeBodyMPC`.
Defaults are the paper's values (section given) or chosen here, with the reason.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from armstone.pipeline.units import Metres, Seconds


#: Q_b of each mode when ``base_weights`` is left out (paper Sec. VI-A).
DEFAULT_BASE_WEIGHT = {"quadratic": 20.0, "barrier": 0.0, "hybrid": 2.0}


class MPCConfig(BaseModel):
    """Whole-body MPC (paper Sec. III-B, IV-B, V)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)

    mode: Literal["quadratic", "barrier", "hybrid"] = Field(
        "hybrid",
        description="how the base reference enters the cost: quadratic C_b (Eq. 6), barrier B_b (Eq. 8) "
        "or hybrid (both) (paper Sec. IV-B; hybrid is the mode the paper printed with, Sec. VI-A)",
    )
    horizon_s: Seconds = Field(4.0, gt=0, description="prediction horizon T, s (paper Sec. III-B)")
    n_intervals: int = Field(
        30,
        ge=2,
        description="shooting intervals over the horizon (chosen here by benchmarks/bench_mpc.py: 30 "
        "geometrically growing intervals track as well as 120 uniform ones at a quarter of the cost)",
    )
    dt_first_s: Seconds | None = Field(
        1.0 / 30.0,
        gt=0,
        description="length of the first interval, s; the rest grow geometrically to fill the horizon; "
        "null = uniform (chosen here: the MPC update period, 1/30 s, since the policy is applied "
        "over about that long before the next update replaces it)",
    )
    ee_position_weight: float = Field(250.0, ge=0, description="Q_ee on the nozzle position error, 1/m^2 (paper Sec. V)")
    ee_roll_pitch_weight: float = Field(
        100.0, ge=0, description="Q_ee on the quaternion error about the nozzle's x and y axes (paper Sec. V)"
    )
    ee_yaw_weight: float = Field(0.0, ge=0, description="Q_ee on the rotation about the nozzle axis (paper Sec. V: 0, free)")
    base_input_weight: float = Field(10.0, gt=0, description="R on each of v_x, v_y (s^2/m^2) and omega (s^2/rad^2) (paper Sec. V)")
    arm_velocity_weight: float = Field(0.1, gt=0, description="R on each joint velocity, s^2/rad^2 (paper Sec. V)")
    barrier_mu: float = Field(5e-3, gt=0, description="mu of the relaxed log barrier, Eq. 4 (paper Sec. III-B)")
    barrier_delta: float = Field(1e-4, gt=0, description="delta of the relaxed log barrier, Eq. 4 (paper Sec. III-B)")
    base_weights: tuple[float, float, float] | None = Field(
        None,
        description="Q_b on the base error (x 1/m^2, y 1/m^2, yaw 1/rad^2); null = the paper's value for "
        "the mode: 20 in quadratic, 2 in hybrid (Sec. VI-A); unused in barrier mode",
    )
    region_sigma: float = Field(25.0, gt=0, description="sigma of Eq. 8, 1/m and 1/rad (paper Sec. IV-B)")
    region_form: Literal["two_sided", "abs"] = Field(
        "two_sided",
        description="'abs': Eq. 8 as written, one margin sigma (r - |e|) per axis, for symmetric regions only "
        "(regions.shape: symmetric); 'two_sided': the region -r_minus <= e <= r_plus as two margins "
        "sigma (r_plus - e) and sigma (r_minus + e), Eq. 8's region when r_minus = r_plus (chosen here: "
        "|e| has a kink where the base sits in hybrid mode, and Gauss-Newton steps chatter across it)",
    )
    region_frame: Literal["world", "reference"] = Field(
        "world",
        description="frame of the regions' r_x, r_y: world axes as Eq. 7 perturbs them (and as "
        "armstone.plan.regions computes them), or the reference base pose's own axes",
    )
    solver: Literal["banded", "riccati", "qp"] = Field(
        "banded",
        description="solver of each Gauss-Newton step: 'banded' (one banded Cholesky, gains from its "
        "factor), 'riccati' (the SLQ/iLQR recursion, Python loop over nodes), 'qp' (sparse QP through "
        "qpsolvers); all give the same step (chosen here: banded is the fastest, benchmarks/bench_mpc.py)",
    )
    qp_backend: str = Field("clarabel", description="qpsolvers backend when solver is 'qp' (the issue's default)")
    kernels: Literal["numba", "numpy"] = Field(
        "numba", description="kinematics, rollout, linearisation and the banded solver's assembly and gains in "
        "compiled numba kernels, or in numpy (the tested reference; both agree to 1e-9) (chosen here: numba, "
        "issue 16: an update's numpy call overhead was 82 % of its time, benchmarks/bench_mpc.py)")
    update_iterations: int = Field(
        1, ge=1, description="Gauss-Newton iterations per update (chosen here: 1, real-time iteration from the warm start)"
    )
    reset_iterations: int = Field(
        30, ge=1, description="iterations of the first update after a reset, from rest (chosen here: converges a "
        "cold start onto the path)"
    )
    line_search: bool = Field(
        False,
        description="backtrack on the true cost in warm-started updates too (cold starts always do) (chosen "
        "here: off; the full step was accepted in every update of the closed-loop tests and the check costs "
        "an extra forward kinematics pass per update)",
    )
    line_search_min_step: float = Field(0.125, gt=0, le=1, description="smallest step length tried (chosen here)")
    armijo_c: float = Field(1e-4, gt=0, lt=1, description="sufficient-decrease constant (Nocedal and Wright's usual 1e-4)")
    step_tolerance: float = Field(
        1e-6, gt=0, description="stop iterating when the largest input change is below this, m/s or rad/s (chosen here)"
    )
    max_ee_error_m: Metres = Field(
        0.1,
        gt=0,
        description="stop (ControlDiverged 'tracking') when the optimised plan keeps the nozzle farther than "
        "this from its reference over the whole tracking window, m (chosen here: the 0.1 m bound of the "
        "paper's SLAM runs, Fig. 9)",
    )
    tracking_window_s: Seconds = Field(
        1.0, ge=0, description="start of the horizon over which max_ee_error_m is checked, s (chosen here)"
    )
    max_cost: float = Field(1e8, gt=0, description="stop (ControlDiverged 'solve') above this optimised cost (chosen here)")
    delay_compensation: Literal["none", "predict"] = Field(
        "predict",
        description="'predict': solve from the state predicted where the next command acts, replaying the "
        "commands already sent over the simulation's delays (delay: block), and evaluate the policy shifted "
        "by the actuation delay (Nav2 MPPI's and OCS2 MRT's pattern); 'none': act on the delayed readings "
        "as if they were current (chosen here: predict; without it the loop diverges at about 60 ms, "
        "sweeps/latency.yaml)",
    )

    @field_validator("base_weights")
    @classmethod
    def _non_negative(cls, v):
        if v is not None and any(w < 0 for w in v):
            raise ValueError("base_weights must be >= 0")
        return v

    @model_validator(mode="after")
    def _grid_fits(self):
        if self.dt_first_s is not None and self.dt_first_s * self.n_intervals > self.horizon_s * (1 + 1e-12):
            raise ValueError(
                f"dt_first_s = {self.dt_first_s} s times n_intervals = {self.n_intervals} exceeds horizon_s = "
                f"{self.horizon_s} s: the intervals only grow from the first one"
            )
        return self

    def to_settings(self):
        """The plain :class:`armstone.control.settings.MPCSettings` this block describes."""
        from armstone.control.settings import MPCSettings

        w_base = self.base_weights
        if w_base is None:
            w_base = (DEFAULT_BASE_WEIGHT[self.mode],) * 3
        return MPCSettings(
            horizon_s=self.horizon_s,
            n_intervals=self.n_intervals,
            dt_first_s=self.dt_first_s,
            w_ee_position=self.ee_position_weight,
            w_ee_roll_pitch=self.ee_roll_pitch_weight,
            w_ee_yaw=self.ee_yaw_weight,
            r_base=self.base_input_weight,
            r_arm=self.arm_velocity_weight,
            barrier_mu=self.barrier_mu,
            barrier_delta=self.barrier_delta,
            base_mode=self.mode,
            w_base=tuple(float(w) for w in w_base),
            region_sigma=self.region_sigma,
            region_form=self.region_form,
            solver=self.solver,
            qp_backend=self.qp_backend,
            kernels=self.kernels,
            update_iterations=self.update_iterations,
            reset_iterations=self.reset_iterations,
            line_search=self.line_search,
            line_search_min_step=self.line_search_min_step,
            armijo_c=self.armijo_c,
            step_tolerance=self.step_tolerance,
            max_ee_error_m=self.max_ee_error_m,
            tracking_window_s=self.tracking_window_s,
            max_cost=self.max_cost,
            delay_compensation=self.delay_compensation,
        )
