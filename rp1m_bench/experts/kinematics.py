"""Fingertip inverse kinematics in actuator space, on a scratch copy of the scene's kinematics."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import least_squares

from rp1m_bench.env.scene import N_HAND_ACTUATORS, Scene
from rp1m_bench.experts import trf

SOLVERS = ("trf", "scipy")  # the same method and solutions; `trf.solve` without least_squares' per-call cost


class HandKinematics:
    """Maps a hand's 19 actuator targets to fingertip positions, and solves the inverse.

    A tendon actuator (the coupled J1+J2 of a finger) is spread equally over its two joints.
    """

    def __init__(self, scene: Scene, hand: int, solver: str = "trf") -> None:
        if solver not in SOLVERS:
            raise ValueError(f"unknown IK solver {solver!r}; known: {', '.join(SOLVERS)}")
        self.solver = solver
        m = scene.model
        self.model = m
        self.data = mujoco.MjData(m)
        acts = scene.hand_actuators[hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS]
        self.sites = scene.fingertip_site[hand * 5 : hand * 5 + 5]
        self.low = scene.action_low[hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS]
        self.high = scene.action_high[hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS]
        # qpos address and dof of each joint an actuator drives, with its share
        self._qadr, self._dof, self._share, self._act = [], [], [], []
        for i, a in enumerate(acts):
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                joints, share = [m.actuator_trnid[a, 0]], 1.0
            else:
                t = m.actuator_trnid[a, 0]
                adr = m.tendon_adr[t]
                joints = [m.wrap_objid[adr + k] for k in range(m.tendon_num[t])]
                share = 1.0 / len(joints)
            for j in joints:
                self._qadr.append(m.jnt_qposadr[j])
                self._dof.append(m.jnt_dofadr[j])
                self._share.append(share)
                self._act.append(i)
        self._qadr = np.array(self._qadr)
        self._dof = np.array(self._dof)
        self._share = np.array(self._share)
        self._act = np.array(self._act)
        self._jac = np.zeros((3, m.nv))
        self._sum = np.zeros((len(self._dof), N_HAND_ACTUATORS))  # joint columns -> actuator columns
        self._sum[np.arange(len(self._dof)), self._act] = self._share
        self.base_qpos = self.data.qpos.copy()

    def set_base(self, qpos: np.ndarray) -> None:
        """Uses `qpos` for every joint the hand's actuators do not drive."""
        self.base_qpos = qpos.copy()

    def fingertips(self, u: np.ndarray) -> np.ndarray:
        """Returns (5, 3) fingertip positions for actuator targets u (19,)."""
        d = self.data
        d.qpos[:] = self.base_qpos
        d.qpos[self._qadr] = u[self._act] * self._share
        mujoco.mj_kinematics(self.model, d)
        return d.site_xpos[self.sites].copy()

    def jacobian(self) -> np.ndarray:
        """Returns (15, 19) d fingertips / d actuator targets at the last `fingertips` call."""
        m, d = self.model, self.data
        mujoco.mj_comPos(m, d)
        rows = np.empty((15, len(self._dof)))
        for f, site in enumerate(self.sites):
            mujoco.mj_jacSite(m, d, self._jac, None, site)
            rows[3 * f : 3 * f + 3] = self._jac[:, self._dof]
        return rows @ self._sum

    def solve(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        weights: np.ndarray,
        u0: np.ndarray,
        iterations: int = 8,
        prior: dict[int, tuple[float, float]] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Returns (actuator targets, fingertip error (5, 3)) putting each fingertip in its box.

        Fingertip f should lie within [lower[f], upper[f]] (per coordinate; equal bounds for an
        exact point), weighted per coordinate (5, 3); `prior` {actuator: (value, weight)} pulls
        those actuators softly toward the values. Bounded trust-region least squares (scipy's
        "trf") from u0, at most `iterations` evaluations: unlike damped least squares clipped to
        the joint limits, it does not stall when a joint reaches its limit (a stretched hand).
        `solver="scipy"` calls `least_squares` itself, "trf" (the default) `trf.solve`, which
        runs the same iterations to the same bits at a fraction of the cost.
        (A projected Levenberg–Marquardt in numpy was tried: 2.7x cheaper, lower residuals, but
        its postures played 0.012-0.025 F1 worse on 17 pool songs.)
        """
        w = np.asarray(weights, dtype=float).ravel()
        pulled = sorted((prior or {}).keys())
        anchor = np.array([prior[i][0] for i in pulled])
        pull = np.array([prior[i][1] for i in pulled])
        prior_rows = np.zeros((len(pulled), N_HAND_ACTUATORS))
        prior_rows[np.arange(len(pulled)), pulled] = pull

        at = {"u": None, "tips": None}  # scipy asks for the Jacobian where it last evaluated

        def tips_at(u):
            if at["u"] is None or not np.array_equal(u, at["u"]):
                at["u"], at["tips"] = u.copy(), self.fingertips(u)
            return at["tips"]

        def residual(u):
            tips = tips_at(u)
            r = (tips - np.clip(tips, lower, upper)).ravel() * w
            return np.concatenate([r, pull * (u[pulled] - anchor)])

        def jacobian(u):
            tips = tips_at(u)  # the scratch data are at u: the site Jacobians are u's
            jac = self.jacobian() * w[:, None]
            jac[((tips > lower) & (tips < upper)).ravel()] = 0.0  # inside its box: no pull
            return np.vstack([jac, prior_rows])

        start = np.clip(u0, self.low, self.high)
        if self.solver == "trf":
            u = trf.solve(residual, jacobian, start, self.low, self.high, iterations)
        else:
            u = least_squares(residual, start, jac=jacobian, bounds=(self.low, self.high), method="trf",
                              max_nfev=iterations).x
        tips = self.fingertips(u)
        return u, np.clip(tips, lower, upper) - tips
