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
        self._damping = np.array([m.dof_damping[d].mean() for d in dofs])
        # each actuator's dofs, flattened, for a harmonic sum per actuator with np.add.reduceat
        self._flat_dofs = np.concatenate(dofs)
        self._dof_starts = np.cumsum([0] + [len(d) for d in dofs[:-1]])
        self._diag_index = m.M_rowadr + m.M_rownnz - 1  # the diagonal of MjData.M (CSR, lower)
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

    def forget_prediction(self) -> None:
        """Skips the next disturbance update (the controls of the last step are unknown)."""
        self._predicted = None

    def _inertia(self, data: mujoco.MjData) -> np.ndarray:
        diag = data.M[self._diag_index]  # joint-space inertia diagonal (with armature)
        # a tendon drives its joints in parallel: the inertia it feels is their harmonic sum
        return 1.0 / np.add.reduceat(1.0 / diag[self._flat_dofs], self._dof_starts)

    def control(self, data: mujoco.MjData, targets: np.ndarray) -> np.ndarray:
        """Returns hand controls (38,) for actuator targets over the next H steps, (H, 38).

        All 38 servos at once: their (A, B) over one step, the free response and the
        lower-triangular response to the controls over the horizon, one batched solve.
        """
        h = len(targets)
        x = data.actuator_length[self._acts]
        v = data.actuator_velocity[self._acts]
        mass = self._inertia(data)
        if self._predicted is not None:
            error = (x - self._predicted) / self._gain0
            self._disturbance += self.observer_gain * np.where(self._observed, error, 0.0)
        a, b = _discrete(self._kp / mass, self._damping / mass)  # (n, 2, 2), (n, 2)
        n = len(x)
        powers = [np.broadcast_to(np.eye(2), (n, 2, 2))]
        for _ in range(h):
            powers.append(a @ powers[-1])
        state = np.stack([x, v], axis=1)
        free = np.stack([(p @ state[:, :, None])[:, 0, 0] for p in powers[1:]], axis=1)  # (n, h)
        markov = np.stack([(p @ b[:, :, None])[:, 0, 0] for p in powers[:h]], axis=1)  # (n, h)
        rows, cols = np.tril_indices(h)
        g = np.zeros((n, h, h))
        g[:, rows, cols] = markov[:, rows - cols]
        ref = targets.T  # (n, h)
        gt = np.swapaxes(g, 1, 2)
        lhs = gt @ g + self.effort * np.eye(h)
        rhs = (gt @ (ref - free)[:, :, None])[:, :, 0] + self.effort * ref
        u = np.linalg.solve(lhs, rhs[:, :, None])[:, 0, 0] - self._disturbance
        self._gain0 = np.maximum(g[:, 0, 0], 1e-3)
        u = np.clip(u, self.low, self.high)
        self._free0 = free[:, 0]
        self.applied(u)
        return u

    def applied(self, u: np.ndarray) -> None:
        """Records the controls actually sent (after any later correction) for the observer."""
        # where this step should end if the model (with the disturbance) is right
        self._predicted = self._free0 + self._gain0 * (u + self._disturbance)


def _discrete(stiffness: np.ndarray, damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Returns (A (n, 2, 2), B (n, 2)) of ẍ = stiffness·(u − x) − damping·ẋ over one control step
    (zero-order hold), for n servos at once: the matrix exponential of the augmented system by
    scaling and squaring of its Taylor series (equal to scipy's `expm` to ~1e-13; batched in
    numpy it costs ~50 µs for the 38 servos, where scipy's loop over them took ~1 ms)."""
    n = len(stiffness)
    cont = np.zeros((n, 3, 3))
    cont[:, 0, 1] = 1.0
    cont[:, 1, 0] = -stiffness
    cont[:, 1, 1] = -damping
    cont[:, 1, 2] = stiffness
    step = _expm(cont * CONTROL_TIMESTEP)
    return step[:, :2, :2], step[:, :2, 2]


def _expm(a: np.ndarray, terms: int = 18) -> np.ndarray:
    """Returns exp(a) of a batch (n, k, k): Taylor series on a / 2^s with |a / 2^s|_1 <= 0.5."""
    norm = np.abs(a).sum(axis=1).max()
    squarings = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    x = a / 2.0**squarings
    eye = np.broadcast_to(np.eye(a.shape[-1]), a.shape)
    out, term = eye.copy(), eye
    for k in range(1, terms + 1):
        term = term @ x / k
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return out
