"""Nozzle inverse kinematics through placo: position plus nozzle axis, yaw about the nozzle free.

The solver is placo's ``KinematicsSolver`` on the assembled URDF with its floating base (the mobile
base) masked, so targets are in the base frame. Tasks and constraints:

- a position task on the nozzle frame and an axis-alignment task mapping the nozzle's z axis onto
  the target axis (world -z while printing); rotation about the nozzle stays free;
- joint limits (``enable_joint_limits``);
- self-collision avoidance on the model's collision pairs (``collisions.json``: non-adjacent
  pairs, the base box included), each mesh replaced by its convex hull so a distance query takes
  tens of microseconds; it is a *soft* constraint (placo's hard one raises "Infeasible QP" on the
  large steps IK takes) and the answer is then *checked*: a solution counts only if
  ``self_collisions`` reports no pair in contact.

Seeds: a query first tries placo from ``q0`` (default ``q_home`` turned toward the target); if
that fails, it runs the batched numpy DLS solver (:mod:`armstone.robot.batch_ik`) from
``candidate_seeds`` diverse seeds at once (``q_home`` turned toward the target, the nearest
configurations of a seed library, random ones), and hands its distinct converged answers to placo,
one after the other, as seeds: placo's QP polishes each (joint limits as hard constraints) and
``self_collisions`` checks it. Then, if none passed, placo runs from the seeds themselves.

Convergence tolerance: position error below ``pos_tol_m`` (default 0.1 mm) and nozzle-axis angle
below ``axis_tol_rad`` (default 1 mrad). Each placo run takes at most ``max_iters`` QP steps;
random seeds come from a generator seeded by ``seed`` (fresh per call, so a call's answer does not
depend on earlier calls).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from armstone.robot.branches import branch_classes
from armstone.robot.kinematics import ArmKinematics

if TYPE_CHECKING:
    from armstone.robot.model import RobotModel


@dataclass
class IKResult:
    """Outcome of one IK query.

    Attributes
    ----------
    q : ndarray, shape (n_joints,)
        Best configuration found (the solution when ``success``).
    success : bool
        Converged within tolerance, within joint limits, and free of self-collision.
    pos_err_m, axis_err_rad : float
        Remaining errors of ``q``.
    iterations : int
        QP steps over all restarts.
    restarts : int
        Seeds tried (1 = the first seed worked).
    collisions : list of (str, str)
        Link pairs in contact at ``q`` (empty on success).
    """

    q: np.ndarray
    success: bool
    pos_err_m: float
    axis_err_rad: float
    iterations: int
    restarts: int
    collisions: list[tuple[str, str]] = field(default_factory=list)


class NozzleIK:
    """Position + nozzle-axis IK of the arm on a fixed base (see the module docstring).

    Parameters
    ----------
    model : RobotModel
    pos_tol_m : float
        Position tolerance, m (default 1e-4).
    axis_tol_rad : float
        Nozzle-axis tolerance, rad (default 1e-3).
    max_iters : int
        QP steps per restart.
    restarts : int
        Seeds to try: the caller's ``q0`` (default ``q_home`` turned toward the target), then the
        nearest configurations of a seed library (``library_size`` random configurations within
        limits, ranked by distance of their nozzle pose to the target), then random
        configurations with joint 1 turned toward the target.
    library_size : int
        Configurations in the seed library (0: none).
    candidate_seeds : int
        Seeds of the batched DLS pass whose converged answers placo tries first (0: skip it).
    self_collision : bool
        Avoid and check self-collision.
    margin_m, trigger_m : float
        placo's self-collision margin (kept distance) and trigger (distance below which a pair
        enters the QP).
    collision_weight : float
        Weight of the soft self-collision constraint relative to the tasks (weight 1).
    avoid_in_loop : bool
        Add placo's self-collision avoidance to every QP step (each step then queries the
        distance of every pair, about 0.75 ms for the Armstone's 167 part pairs). Off by default:
        the solver converges without it and each restart's answer is checked for contact, which
        with the seed library finds as many solutions at a tenth of the cost.
    seed : int
        Seed of the restart generator.
    """

    def __init__(
        self,
        model: RobotModel,
        *,
        pos_tol_m: float = 1e-4,
        axis_tol_rad: float = 1e-3,
        max_iters: int = 60,
        restarts: int = 12,
        self_collision: bool = True,
        margin_m: float = 0.002,
        trigger_m: float = 0.03,
        collision_weight: float = 100.0,
        avoid_in_loop: bool = False,
        library_size: int = 4000,
        candidate_seeds: int = 48,
        seed: int = 0,
    ) -> None:
        import coal
        import placo

        self.model = model
        self.pos_tol_m, self.axis_tol_rad = pos_tol_m, axis_tol_rad
        self.max_iters, self.restarts, self.seed = max_iters, restarts, seed
        self.candidate_seeds = candidate_seeds
        self._kin = ArmKinematics.from_model(model)
        self.self_collision = self_collision
        flags = 0 if self_collision else placo.Flags.ignore_collisions
        self.robot = placo.RobotWrapper(str(model.urdf_path), flags)
        for g in self.robot.collision_model.geometryObjects:
            if isinstance(g.geometry, coal.BVHModelBase):
                g.geometry.buildConvexRepresentation(False)
                g.geometry = g.geometry.convex
        self._geom_link = [
            self.robot.model.frames[g.parentFrame].name for g in self.robot.collision_model.geometryObjects
        ]
        s = placo.KinematicsSolver(self.robot)
        s.mask_fbase(True)
        s.enable_joint_limits(True)
        self._pos = s.add_position_task(model.nozzle_link, np.zeros(3))
        self._pos.configure("nozzle_position", "soft", 1.0)
        self._axis = s.add_axisalign_task(model.nozzle_link, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0]))
        self._axis.configure("nozzle_axis", "soft", 1.0)
        if self_collision and avoid_in_loop:
            c = s.add_avoid_self_collisions_constraint()
            c.self_collisions_margin = margin_m
            c.self_collisions_trigger = trigger_m
            c.configure("self_collisions", "soft", collision_weight)
        s.add_regularization_task(1e-5)
        self.solver = s
        self._lo, self._hi = model.q_lower, model.q_upper
        self._arm2base = model.base2arm
        self._library_q = np.zeros((0, model.n_joints))
        if library_size > 0:
            from armstone.robot.kinematics import WholeBodyKinematics

            lib_rng = np.random.default_rng([seed, 1])
            q = lib_rng.uniform(self._lo, self._hi, size=(library_size, model.n_joints))
            T = WholeBodyKinematics.from_model(model).world2nozzle(np.zeros(3), q)
            self._library_q = q
            self._library_p = T[:, :3, 3]
            self._library_z = T[:, :3, 2]

    # ------------------------------------------------------------------ helpers
    def _set_q(self, q: np.ndarray) -> None:
        for name, v in zip(self.model.joint_names, q):
            self.robot.set_joint(name, float(v))
        self.robot.update_kinematics()

    def _get_q(self) -> np.ndarray:
        return np.array([self.robot.get_joint(n) for n in self.model.joint_names])

    def _errors(self, p: np.ndarray, axis: np.ndarray) -> tuple[float, float]:
        T = self.robot.get_T_world_frame(self.model.nozzle_link)
        e_pos = float(np.linalg.norm(T[:3, 3] - p))
        e_ax = float(np.arccos(np.clip(T[:3, 2] @ axis, -1.0, 1.0)))
        return e_pos, e_ax

    def collisions(self, q: np.ndarray) -> list[tuple[str, str]]:
        """Link pairs in contact (convex hulls) at arm configuration ``q`` (shape (n_joints,))."""
        self._set_q(q)
        return self._contacts()

    def _contacts(self) -> list[tuple[str, str]]:
        if not self.self_collision:
            return []
        return sorted({
            tuple(sorted((self._geom_link[c.objA], self._geom_link[c.objB])))
            for c in self.robot.self_collisions(False)
        })

    def _seeds(self, p_base: np.ndarray, axis: np.ndarray, q0: np.ndarray | None) -> list[np.ndarray]:
        rng = np.random.default_rng(self.seed)
        p_arm = np.linalg.solve(self._arm2base, np.append(p_base, 1.0))[:3]
        toward = float(np.arctan2(p_arm[1], p_arm[0]))
        home = self.model.q_home.copy()
        home[0] = toward
        seeds = [np.array(q0, float) if q0 is not None else home]
        if len(self._library_q) and self.restarts > 1:
            # nozzle pose distance: position in metres plus 0.1 m per unit of axis mismatch
            cost = np.sum((self._library_p - p_base) ** 2, axis=1) + 0.01 * np.sum((self._library_z - axis) ** 2, axis=1)
            n_lib = max(1, self.restarts // 2)
            chosen: list[np.ndarray] = []
            near = np.argpartition(cost, min(20 * n_lib, len(cost) - 1))[: 20 * n_lib]
            for i in near[np.argsort(cost[near])]:  # nearest first, but from distinct branches
                q = self._library_q[i]
                if all(np.max(np.abs(q[1:] - c[1:])) > 0.5 for c in chosen):
                    chosen.append(q.copy())
                if len(chosen) == n_lib:
                    break
            seeds.extend(chosen)
        while len(seeds) < self.restarts:
            s = rng.uniform(self._lo, self._hi)
            s[0] = toward + rng.normal(0.0, 0.2)
            seeds.append(s)
        seeds = seeds[: max(self.restarts, 1)]
        for s in seeds:  # aim angles into the joint range, 2 pi at a time
            for i in range(len(s)):
                while s[i] > self._hi[i]:
                    s[i] -= 2 * np.pi
                while s[i] < self._lo[i]:
                    s[i] += 2 * np.pi
            np.clip(s, self._lo + 1e-6, self._hi - 1e-6, out=s)
        return seeds

    # ------------------------------------------------------------------ public API
    def solve(self, p_base: np.ndarray, axis_base: np.ndarray = (0.0, 0.0, -1.0), q0: np.ndarray | None = None,
              branch: int | None = None) -> IKResult:
        """Joint angles putting the nozzle tip at ``p_base`` with its axis along ``axis_base``.

        Parameters
        ----------
        p_base : array-like, shape (3,)
            Target tip position in the base frame, m.
        axis_base : array-like, shape (3,)
            Target nozzle axis in the base frame (normalised here); printing uses (0, 0, -1).
        q0 : array-like, shape (n_joints,), optional
            First seed (default: ``q_home`` with joint 1 turned toward the target).
        branch : int, optional
            Accept only solutions of this IK branch class (:mod:`armstone.robot.branches`);
            the batched candidates of other classes are not tried.

        Returns
        -------
        IKResult
        """
        p = np.asarray(p_base, float)
        axis = np.asarray(axis_base, float)
        axis = axis / np.linalg.norm(axis)
        self._pos.target_world = p
        self._axis.targetAxis_world = axis
        best: IKResult | None = None
        best_key: tuple[bool, float] = (False, -np.inf)
        iters = 0
        seeds = self._seeds(p, axis, q0)
        candidates: list[np.ndarray] = []
        order = seeds[:1]  # the first seed alone (cheap when the target is easy), then the candidates
        k = 0
        while k < len(order):
            seed = order[k]
            k += 1
            self._set_q(seed)
            e_pos, e_ax = self._errors(p, axis)
            for _ in range(self.max_iters):
                if e_pos < self.pos_tol_m and e_ax < self.axis_tol_rad:
                    break
                try:
                    self.solver.solve(True)
                except RuntimeError:  # placo's QP went infeasible from this seed: next seed
                    break
                self.robot.update_kinematics()
                iters += 1
                e_pos, e_ax = self._errors(p, axis)
            q = self._get_q()
            converged = e_pos < self.pos_tol_m and e_ax < self.axis_tol_rad
            within = bool(np.all(q >= self._lo - 1e-9) and np.all(q <= self._hi + 1e-9))
            contacts = self._contacts() if converged else []
            in_class = branch is None or int(branch_classes(self._kin, q)) == branch
            res = IKResult(q, converged and within and not contacts and in_class, e_pos, e_ax, iters, k, contacts)
            if res.success:
                return res
            if best is None or (converged, -e_pos) > best_key:
                best, best_key = res, (converged, -e_pos)
            if k == 1:
                candidates = self._candidates(p, axis, seeds)
                if branch is not None and candidates:
                    cls = branch_classes(self._kin, np.array(candidates))
                    candidates = [c for c, k_ in zip(candidates, cls) if int(k_) == branch]
                order = order + candidates + seeds[1:]
        assert best is not None
        best.iterations, best.restarts = iters, len(candidates) + len(seeds)
        return best

    def _candidates(self, p_base: np.ndarray, axis: np.ndarray, seeds: list[np.ndarray]) -> list[np.ndarray]:
        """Distinct converged answers of a batched DLS pass from diverse seeds (at most ``restarts``)."""
        if self.candidate_seeds <= 0:
            return []
        from armstone.robot.batch_ik import solve_axis_ik

        rng = np.random.default_rng([self.seed, 2])
        extra = max(self.candidate_seeds - len(seeds), 0)
        q0 = np.concatenate([np.array(seeds).reshape(-1, self.model.n_joints),
                             rng.uniform(self._lo, self._hi, size=(extra, self.model.n_joints))])
        A2B = self._arm2base
        p_arm = A2B[:3, :3].T @ (p_base - A2B[:3, 3])
        z_arm = A2B[:3, :3].T @ axis
        n = len(q0)
        q, ok = solve_axis_ik(self._kin, np.tile(p_arm, (n, 1)), np.tile(z_arm, (n, 1)), q0, self._lo, self._hi,
                              max_iters=self.max_iters, pos_tol_m=0.5 * self.pos_tol_m,
                              axis_tol_rad=0.5 * self.axis_tol_rad)
        # distinct branches first: answers that differ in a joint other than the last (which only
        # turns the nozzle about its axis), then the rest, so that turns of one branch do not
        # crowd the others out of the ``restarts`` kept
        branches: list[np.ndarray] = []
        others: list[np.ndarray] = []
        for qi in q[ok]:
            if all(np.max(np.abs((qi[:-1] - c[:-1] + np.pi) % (2 * np.pi) - np.pi)) > 0.05 for c in branches):
                branches.append(qi)
            elif all(np.max(np.abs(qi - c)) > 1e-3 for c in branches + others):
                others.append(qi)
        return [np.clip(qi, self._lo + 1e-6, self._hi - 1e-6) for qi in (branches + others)[: self.restarts]]

    def solve_world(
        self,
        p_world: np.ndarray,
        base_xyyaw: np.ndarray,
        axis_world: np.ndarray = (0.0, 0.0, -1.0),
        q0: np.ndarray | None = None,
        branch: int | None = None,
    ) -> IKResult:
        """:meth:`solve` for a world target seen from base pose ``(x, y, yaw)`` (shape (3,))."""
        x, y, yaw = np.asarray(base_xyyaw, float)
        c, s = np.cos(yaw), np.sin(yaw)
        Rt = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # base2world rotation
        p = Rt @ (np.asarray(p_world, float) - [x, y, 0.0])
        return self.solve(p, Rt @ np.asarray(axis_world, float), q0, branch)
