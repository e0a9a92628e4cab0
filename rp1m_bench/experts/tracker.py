"""Dynamics-aware tracking of actuator targets: per-servo model-predictive control.

The position servos lag their targets: a forearm (kp 300, 3.8 kg) takes ~0.5 s to travel 10 cm
when simply told where to go, and the wrists (kp 8-10) carry the whole hand. Each actuator is
modelled as the second-order system it is — m·ẍ = kp·(u − x) − c·ẋ, with m the current joint-space
inertia seen by the actuator and c its joint damping (gravity is compensated) — discretised
exactly over a 50 ms control step. Every step, the controls over the next H steps that best put
the actuator on its next H targets are found in closed form, and the first is applied: the servo
is overdriven exactly as much as its dynamics need.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.linalg import expm

from rp1m_bench.env.scene import CONTROL_TIMESTEP, Scene


class ServoTracker:
    """Maps (simulator state, next H actuator targets) to the 38 hand controls."""

    def __init__(
        self, scene: Scene, horizon: int = 3, effort: float = 0.01, observer_gain: float = 0.5
    ) -> None:
        m = scene.model
        self.model, self.horizon, self.effort = m, horizon, effort
        self.low, self.high = scene.action_low[:-1], scene.action_high[:-1]
        acts = scene.hand_actuators
        self._acts = acts
        self._kp = m.actuator_gainprm[acts, 0].copy()
        dofs = []
        for a in acts:
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                dofs.append([m.jnt_dofadr[m.actuator_trnid[a, 0]]])
            else:
                t = m.actuator_trnid[a, 0]
                dofs.append([m.jnt_dofadr[m.wrap_objid[m.tendon_adr[t] + k]] for k in range(m.tendon_num[t])])
        self._dofs = dofs
        self._damping = np.array([m.dof_damping[d].mean() for d in dofs])
        self._full = np.zeros((m.nv, m.nv))
        # Offset-free control for the servos that carry the hand (wrists, forearm sliders): key
        # reaction forces push them off target, so a constant input disturbance is estimated from
        # each step's prediction error and cancelled. Fingers go without: when a finger is held
        # on the key bed its target is out of reach on purpose, and an integrator would wind up.
        names = scene.actuator_names
        self._observed = np.array([n.endswith(("WRJ2", "WRJ1", "forearm_tx", "forearm_ty")) for n in names])
        self.observer_gain = observer_gain
        self.reset()

    def reset(self) -> None:
        """Forgets the disturbance estimates (call at the start of an episode)."""
        self._disturbance = np.zeros(len(self._acts))
        self._predicted = None
        self._gain0 = np.ones(len(self._acts))

    def _inertia(self, data: mujoco.MjData) -> np.ndarray:
        mujoco.mj_fullM(self.model, data, self._full)
        diag = np.diag(self._full)  # joint-space inertia diagonal (with armature)
        # a tendon drives its joints in parallel: the inertia it feels is their harmonic sum
        return np.array([1.0 / np.sum(1.0 / diag[d]) for d in self._dofs])

    def control(self, data: mujoco.MjData, targets: np.ndarray) -> np.ndarray:
        """Returns hand controls (38,) for actuator targets over the next H steps, (H, 38)."""
        h = len(targets)
        x = data.actuator_length[self._acts]
        v = data.actuator_velocity[self._acts]
        mass = self._inertia(data)
        if self._predicted is not None:
            error = (x - self._predicted) / self._gain0
            self._disturbance += self.observer_gain * np.where(self._observed, error, 0.0)
        u = np.empty(len(x))
        predicted = np.empty(len(x))
        for i in range(len(x)):
            a, b = _discrete(self._kp[i] / mass[i], self._damping[i] / mass[i])
            # positions over the horizon: free response + lower-triangular response to controls
            g = np.zeros((h, h))
            free = np.zeros(h)
            state = np.array([x[i], v[i]])
            powers = [np.eye(2)]
            for k in range(h):
                state = a @ state
                free[k] = state[0]
                powers.append(a @ powers[-1])
                for j in range(k + 1):
                    g[k, j] = (powers[k - j] @ b)[0]
            ref = targets[:, i]
            lhs = g.T @ g + self.effort * np.eye(h)
            rhs = g.T @ (ref - free) + self.effort * ref
            u[i] = np.linalg.solve(lhs, rhs)[0] - self._disturbance[i]
            self._gain0[i] = max(g[0, 0], 1e-3)
            predicted[i] = free[0]
        u = np.clip(u, self.low, self.high)
        self._free0 = predicted
        self.applied(u)
        return u

    def applied(self, u: np.ndarray) -> None:
        """Records the controls actually sent (after any later correction) for the observer."""
        # where this step should end if the model (with the disturbance) is right
        self._predicted = self._free0 + self._gain0 * (u + self._disturbance)


_DISCRETE_CACHE: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}


def _discrete(stiffness: float, damping: float) -> tuple[np.ndarray, np.ndarray]:
    """Returns (A, B) of ẍ = stiffness·(u − x) − damping·ẋ over one control step (zero-order hold)."""
    key = (round(stiffness, 3), round(damping, 3))
    if key not in _DISCRETE_CACHE:
        cont = np.array([[0.0, 1.0, 0.0], [-stiffness, -damping, stiffness], [0.0, 0.0, 0.0]])
        step = expm(cont * CONTROL_TIMESTEP)
        _DISCRETE_CACHE[key] = (step[:2, :2], step[:2, 2])
    return _DISCRETE_CACHE[key]
