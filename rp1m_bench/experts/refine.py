"""One-step search in the simulator: try small corrections of the tracked controls, keep the
best per hand under the step's key-press F1.

The plan and the tracker get a finger within millimetres of its key; whether the key goes past
the 0.5° threshold, or a neighbour goes down with it, is decided by contact details no model
here captures. MuJoCo does: each candidate is simulated for one control step from the current
state, and each hand keeps the candidate that scores best on its own keys. When one trial
simulated both hands' kept corrections (the same candidate, or with `hold` a settled hand holding
its own while the other searched), that simulated step is the env's next step (`outcome`, for `offer_step`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rp1m_bench.env.scene import KEY_ACTIVATION_THRESHOLD, N_HAND_ACTUATORS, Scene, advance

WRIST_STEPS = (0.04, -0.04, 0.12, -0.12)  # rad of wrist pitch tried
TARGETED_ROUNDS = 4  # corrections aimed at the last simulated outcome's mistakes
LATERAL_STEPS = (0.003, -0.003, 0.007, -0.007)  # m of forearm travel tried
SEARCHES = ("gated", "every")
REPEAT = " (repeat)"  # the suffix of a traced trial that reused an outcome simulated earlier at the step
CHAINS = ("last", "best")  # what the gated search's next aimed correction builds on (see `_search_gated`)
# The gated search's orders of its fixed corrections (indices into `_candidates`), from how often
# each correction won the full search on 8 pool songs (3,361 steps x 2 hands), where it raised F1 +
# where it only firmed the press: wrist -0.12 97 + 648, wrist -0.04 25 + 260, deeper 78 + 101,
# wrist +0.12 88 + 19, wrist +0.04 47 + 53, lifted idle fingers 10 + 84, lateral +-7 mm 7 + 97,
# +-3 mm 2 + 15. "wins" orders by all wins, "f1" by the wins that raised F1.
ORDERS = {"wins": (4, 2, 9, 3, 1, 10, 7, 8, 5, 6), "f1": (4, 3, 9, 1, 2, 10, 7, 8, 5, 6)}
CANDIDATE_NAMES = ("tracked", "wrist +0.04", "wrist -0.04", "wrist +0.12", "wrist -0.12", "lateral +3 mm",
                   "lateral -3 mm", "lateral +7 mm", "lateral -7 mm", "deeper", "lift idle")  # `_candidates`' order
# The gated search's defaults since the evening of 2026-12-20 (before: `expert:aimed=2,hold=on,miss_patience=3`;
# the measurements are in `OneStepRefiner`'s docstring).
GATED_AIMED = 4  # corrections aimed at the last outcome's mistakes, tried first (each built on the one before)
PATIENCE = 3  # corrections in a row that improve no unsettled hand end the search
MISS_PATIENCE = 99  # the same while a planned due key (within reach, with `reach`) is still up: on to the budget
# A press this firm and clean is not searched further (see `_settled`). 0.8, not the earlier 0.95:
# on the 150-song pool, side by side, the same F1 (-0.0001 +- 0.0018 paired) for 9% less CPU
# (benchmarks/results/expert_firm_pool150_intel.json); `expert:firm=0.95` is the earlier setting.
FINE_SHAPING = 0.8
# A planned due key whose finger, after the tracked controls' step, is further than REACH_DY to its side
# or REACH_DZ above its press point is out of one step's reach: no correction here moves a finger that far
# in 50 ms (in a trace of a few pool songs such misses were seldom fixed by any correction). With `reach`
# on, such a key counts as no miss: it neither unsettles its hand nor keeps the gated search going.
REACH_DY = 0.02  # m
REACH_DZ = 0.03  # m


@dataclass(frozen=True)
class SearchSettings:
    """How `OneStepRefiner` searches; the fields are the planned expert's options of the same names
    (`expert:search=every,budget=6,...`), their defaults the expert's."""

    search: str = "gated"  # or "every": every correction at every step (the expert's earlier search)
    budget: int = 8  # corrections the gated search tries at most per step
    hold: bool = False  # on: the gated search keeps a settled hand's best correction in its later trials
    firm: float = FINE_SHAPING  # a press this firm and clean settles its hand (see `_settled`)
    patience: int = PATIENCE  # corrections in a row that improve no unsettled hand end the search
    miss_patience: int | None = MISS_PATIENCE  # the same while a planned due key (within reach) is up (None: patience)
    aimed: int = GATED_AIMED  # chained corrections aimed at an outcome's mistakes, tried first
    chain: str = "last"  # what each aimed correction builds on: the last aimed trial, or each hand's "best"
    lead: int = 0  # corrections of the order the gated search tries before the aimed ones
    order: str = "wins"  # the order of the gated search's fixed corrections (ORDERS)
    memo: bool = True  # a trial of controls already simulated this step reuses that outcome
    reach: bool = False  # on: due keys out of one step's reach (REACH_DY, REACH_DZ) count as no miss (gated search)

    def __post_init__(self) -> None:
        for name, value, known in (("search", self.search, SEARCHES), ("chain", self.chain, CHAINS),
                                   ("order", self.order, tuple(ORDERS))):
            if value not in known:
                raise ValueError(f"unknown {name} {value!r}; known: {', '.join(known)}")
        for name, value in (("patience", self.patience), ("miss_patience", self.miss_patience)):
            if value is not None and value < 1:
                raise ValueError(f"{name} must be at least 1 (fruitless corrections before a search stops), "
                                 f"got {value}")
        if self.lead < 0:
            raise ValueError(f"lead must be at least 0 (corrections tried before the aimed ones), "
                             f"got {self.lead}")
        if self.aimed < 0:
            raise ValueError(f"aimed must be at least 0 (aimed corrections the gated search tries first), "
                             f"got {self.aimed}")


class OneStepRefiner:
    """Picks, per hand, the best of a few control corrections by simulating one step.

    search="gated" (the default) simulates the tracked controls first and searches only while a
    hand's outcome is unsettled (a planned due key not down, with `reach` only one within reach, a
    key down that is not due, or a half-pressed neighbour), trying corrections in the order `order`
    (ORDERS); it stops when both hands are settled, after `budget` corrections, or after `patience`
    (PATIENCE) in a row that helped neither (`miss_patience` in a row while a planned due key,
    within reach with `reach`, is still up); with `hold`, a settled hand keeps its best correction
    in the later trials. `aimed` (default GATED_AIMED) is how many corrections aimed at the last
    outcome's mistakes, each built on the one before, it tries first (the full search chains
    TARGETED_ROUNDS of them, after the others).
    search="every" tries every correction at every step (the expert's earlier search; `budget`,
    `hold`, `firm`, the patiences, `aimed`, `chain`, `lead` and `order` are the gated search's).
    (Tried against the defaults before 2026-12-20 evening, `aimed=2,hold=on,miss_patience=3`, "the default" below:
    trying the last step's kept corrections first, right after the tracked controls, was tried:
    -0.0075 +- 0.0045 F1 on the first 25 pool songs, paired, for 2% less CPU. Keeping `miss_patience`
    only for due keys already at least 10% / 30% / 60% down in the best outcome was tried: it kept
    +0.0038 / +0.0037 / +0.0006 of `miss_patience=99`'s +0.0070 over the default on those songs for
    6% / 9% / 11% less CPU than it: keys barely moving are the ones its extra corrections win.
    benchmarks/results/expert_carry_pool25_rejected.json, expert_near_pool25_rejected.json. Searching
    a due key the last step's search left up with `patience`, not `miss_patience`, was tried: 1.13x
    the default's simulations instead of 1.20x, none of the F1 kept, expert_pool50_giveup_amd.json.
    Simulating the candidates with physics steps twice the env's (5 of 0.01 s) was tried: a simulation
    ~0.57x the CPU, but F1 -0.014 +- 0.007 for the default and -0.022 +- 0.007 for the aimed variant
    on the 12 in-distribution songs, paired: it mispredicts presses, expert_coarse_id12_rejected.json.)
    The defaults now, `aimed=4,hold=off,miss_patience=99`, play like search="every" (-0.0031 +- 0.0019 on
    the 150-song pool under sleep, paired, 0.809 against its 0.806 with the little fingers disabled) for
    1.38x the earlier default's CPU, 0.46x search="every"'s (median per-song ratios, each song played by
    every actor in turn; +0.0059 +- 0.0013 over the earlier default, better on 100 of 150): the chained
    aimed corrections are what the earlier default lacked (benchmarks/results/expert_pool150_interleaved_zen4.json,
    expert_id_4fingers_sleep_zen4.json). `reach=on` (a due key out of one step's reach counts as no miss) was
    tried against them: the same F1 (-0.0004 +- 0.0012 on the pool, paired) for 0.92x the simulations and 0.96x
    the CPU; left off (expert_reach_pool150.json).
    """

    def __init__(self, scene: Scene, settings: SearchSettings = SearchSettings()) -> None:
        self.scene = scene
        layout = scene.hand_layout
        self._wrist, self._tx = layout.wrist_pitch, layout.forearm_tx
        self._flex = {f: layout.flexion(f) for f in range(5)}  # (J3, distal) per finger
        self.model = scene.model
        self._scratch: list[mujoco.MjData] = []  # one per candidate simulated this step
        self._trials = 0
        self.outcome: mujoco.MjData | None = None  # the kept candidate's simulated step, if both hands kept one
        self.low, self.high = scene.action_low[:-1], scene.action_high[:-1]
        self._key_max = scene.key_range[:, 1]
        self.settings = settings
        self.hold_settled = settings.hold and settings.search == "gated"
        self.miss_patience = settings.patience if settings.miss_patience is None else settings.miss_patience
        self.order = ORDERS[settings.order]
        self.simulated = 0  # one-step simulations so far (for cost accounting)
        # a list to trace each search into (None: no trace): per step, each trial's correction (a name
        # of CANDIDATE_NAMES or "aimed N"), both hands' scores and F1, and whether each hand ended settled
        self.trace: list | None = None

    def _candidates(self, pressing: list[set[int]]) -> list[np.ndarray]:
        """Returns 38-dim control corrections; each changes both hands the same way.

        Order: none, the wrist pitches, the lateral shifts, deeper presses, lifted idle fingers.
        """
        deltas = [np.zeros(2 * N_HAND_ACTUATORS)]

        def both(fn) -> np.ndarray:
            d = np.zeros(2 * N_HAND_ACTUATORS)
            for hand in (0, 1):
                fn(d[hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS], pressing[hand])
            return d

        def wrist(amount):
            return both(lambda d, p: d.__setitem__(self._wrist, amount))

        def lateral(amount):
            return both(lambda d, p: d.__setitem__(self._tx, amount))

        def deeper(d, p):
            for f in p:
                j3, j0 = self._flex[f]
                d[j3] += 0.15
                d[j0] += 0.3

        def lift_idle(d, p):
            for f in set(range(5)) - p:
                j3, j0 = self._flex[f]
                d[j3] -= 0.25
                d[j0] -= 0.3

        deltas += [wrist(a) for a in WRIST_STEPS] + [lateral(a) for a in LATERAL_STEPS]
        deltas += [both(deeper), both(lift_idle)]
        return deltas

    def _simulate(self, data: mujoco.MjData, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Returns (key activations, key depths in [0, 1], fingertips) one step after controls u."""
        self.simulated += 1
        if self._trials == len(self._scratch):
            self._scratch.append(mujoco.MjData(self.model))
        m, s = self.model, self._scratch[self._trials]
        self._trials += 1
        mujoco.mj_copyData(s, m, data)
        s.ctrl[self.scene.hand_actuators] = u
        advance(m, s)
        angle = np.clip(s.qpos[self.scene.key_qpos], 0.0, self._key_max)
        active = np.abs(angle - self._key_max) <= KEY_ACTIVATION_THRESHOLD
        return active, angle / self._key_max, s.site_xpos[self.scene.fingertip_site].copy()

    def _targeted(self, active, goal_keys, tips, key_xy, finger_of_key) -> np.ndarray:
        """Returns a correction aimed at one simulated outcome's mistakes, finger by finger."""
        delta = np.zeros(2 * N_HAND_ACTUATORS)
        for k in np.flatnonzero(goal_keys & ~active):  # a due key not down: push its finger
            f = finger_of_key[k]
            if f >= 0 and f % 5 != 0:
                j3, j0 = self._flex[f % 5]
                base = (f // 5) * N_HAND_ACTUATORS
                delta[base + j3] += 0.15
                delta[base + j0] += 0.3
        pressing = set(int(f) for f in finger_of_key[goal_keys] if f >= 0)
        for k in np.flatnonzero(active & ~goal_keys):  # a wrong key down: lift the idle finger on it
            f = int(np.argmin(np.linalg.norm(tips[:, :2] - key_xy[k], axis=1)))
            if f not in pressing and f % 5 != 0:
                j3, j0 = self._flex[f % 5]
                base = (f // 5) * N_HAND_ACTUATORS
                delta[base + j3] -= 0.25
                delta[base + j0] -= 0.3
        return delta

    def refine(
        self,
        data: mujoco.MjData,
        u: np.ndarray,
        goal_keys: np.ndarray,
        finger_of_key: np.ndarray,
        split_y: float,
        key_points: np.ndarray,
    ) -> np.ndarray:
        """Returns u corrected per hand by the candidate that best plays `goal_keys` next step.

        finger_of_key (88,) is the plan's finger for each due key; split_y divides the keys
        between the hands for scoring; key_points (88, 3) are the keys' press points.
        """
        key_xy = key_points[:, :2]
        regions = (key_xy[:, 1] >= split_y, key_xy[:, 1] < split_y)
        pressing = [{int(f) for f in finger_of_key if 0 <= f < 5}, {int(f) - 5 for f in finger_of_key if f >= 5}]
        planned = goal_keys & (finger_of_key >= 0)
        due = planned  # the planned due keys a miss of which counts (`reach`: those within reach)
        # per hand: (score, delta, settled, trial, a planned due key not down) of its best outcome
        best = [[-np.inf, None, False, -1, True], [-np.inf, None, False, -1, True]]
        self._trials = 0
        simulated = []  # the correction each trial simulated

        cfg = self.settings
        steps = []  # (name, both hands' scores, both hands' F1) of each trial, for `trace`
        outcomes = []  # each simulation's (key activations, key depths, fingertips)
        seen = {}  # the controls of each simulation this step -> its index

        def trial(delta, name: str) -> tuple:
            """Simulates u + delta; returns the outcome and whether it improved an unsettled hand.
            With `hold`, a hand already settled keeps its best correction (the hands do not interact
            within a step), so the trial that settles the other hand simulates exactly the chosen controls."""
            nonlocal due
            if self.hold_settled:
                delta = delta.copy()
                for hand in (0, 1):
                    if best[hand][2]:
                        sl = _hand_slice(hand)
                        delta[sl] = best[hand][1][sl]
            controls = np.clip(u + delta, self.low, self.high)
            key = controls.tobytes()
            again = seen.get(key) if cfg.memo else None
            if again is None:
                simulated.append(delta)
                outcome = self._simulate(data, controls)
                index = self._trials - 1
                seen[key] = index
                outcomes.append(outcome)
                if index == 0 and cfg.reach:
                    due = planned & _within_reach(finger_of_key, outcome[2], key_points)
            else:  # these controls were simulated this step: the same outcome, no new best (`memo`)
                index, outcome = again, outcomes[again]
            improved = False
            scores, f1s = [], []
            for hand, region in enumerate(regions):
                active, depth = outcome[0][region], outcome[1][region]
                score, f1 = _score(goal_keys[region], active, depth)
                scores.append(score)
                f1s.append(f1)
                if score > best[hand][0] + 1e-9:
                    improved |= not best[hand][2]
                    settled = _settled(goal_keys[region], due[region], active, depth, cfg.firm)
                    best[hand] = [score, delta, settled, index, bool(np.any(due[region] & ~active))]
            if self.trace is not None:
                steps.append((name if again is None else name + REPEAT, *scores, *f1s))
            return outcome, improved

        def best_so_far() -> tuple:
            """Returns each hand's best correction as one, and its outcome (the hands' parts of
            their best trials' outcomes; the hands do not interact within a step)."""
            delta = np.zeros(2 * N_HAND_ACTUATORS)
            active, tips = np.zeros(len(goal_keys), dtype=bool), np.zeros((10, 3))
            for hand, region in enumerate(regions):
                sl = _hand_slice(hand)
                delta[sl] = best[hand][1][sl]
                found = outcomes[best[hand][3]]
                active[region] = found[0][region]
                tips[5 * hand : 5 * hand + 5] = found[2][5 * hand : 5 * hand + 5]
            return delta, (active, None, tips)

        def targeted(delta, outcome):
            active, _, tips = outcome
            return delta + self._targeted(active, goal_keys, tips, key_xy, finger_of_key)

        if cfg.search == "every":
            self._search_every(self._candidates(pressing), trial, targeted)
        else:
            self._search_gated(lambda: self._candidates(pressing), trial, targeted, best, best_so_far)
        if self.trace is not None:
            self.trace.append({"trials": steps, "settled": [bool(b[2]) for b in best]})
        out = u.copy()
        for hand in (0, 1):
            sl = _hand_slice(hand)
            out[sl] = np.clip(u[sl] + best[hand][1][sl], self.low[sl], self.high[sl])
        self.outcome = None  # a trial simulated with exactly `out`, if one was
        for index in {best[0][3], best[1][3]}:
            if all(np.array_equal(simulated[index][_hand_slice(h)], best[h][1][_hand_slice(h)]) for h in (0, 1)):
                self.outcome = self._scratch[index]
        return out

    @staticmethod
    def _search_every(candidates, trial, targeted) -> None:
        """Tries every correction, and a targeted one after the first and after each last one."""
        targeted_round = 0
        i = 0
        while i < len(candidates):
            delta = candidates[i]
            name = CANDIDATE_NAMES[i] if i < len(CANDIDATE_NAMES) else f"aimed {i - len(CANDIDATE_NAMES) + 1}"
            outcome, _ = trial(delta, name)
            if i == 0 or (TARGETED_ROUNDS > 1 and i == len(candidates) - 1 and targeted_round < TARGETED_ROUNDS):
                # after seeing an outcome, add a correction aimed at its mistakes
                aimed = targeted(delta, outcome)
                targeted_round += 1
                if not np.array_equal(aimed, delta):
                    candidates.append(aimed)
            i += 1

    def _search_gated(self, make_candidates, trial, targeted, best, best_so_far) -> None:
        """Simulates the tracked controls; while a hand is not settled (see `_settled`), tries
        corrections: first the first `lead` of the order (ORDERS), then up to `aimed` aimed at the
        mistakes of the last aimed trial's outcome and built on its correction (the tracked
        controls' for the first; chain="last"), or of each hand's best outcome so far and built
        on its best correction (chain="best"), then the rest of the order; it stops after
        `budget` corrections, or after `patience` in a row that improve no unsettled hand (the
        mistake is one no correction fixes; `miss_patience` while a hand's best outcome leaves a
        planned due key up, within reach with `reach`). The corrections are built only when the
        tracked controls' outcome leaves a hand unsettled."""
        cfg = self.settings
        delta = np.zeros(2 * N_HAND_ACTUATORS)  # the tracked controls, as `_candidates()[0]`
        outcome, _ = trial(delta, CANDIDATE_NAMES[0])
        tried = misses = 0
        candidates = None

        def done() -> bool:
            if tried >= cfg.budget or all(b[2] for b in best):
                return True
            return misses >= (self.miss_patience if any(b[4] for b in best) else cfg.patience)

        def fixed(order) -> bool:
            """Tries the fixed corrections of `order`; returns True when the search is done."""
            nonlocal candidates, tried, misses
            for i in order:
                if done():
                    return True
                candidates = candidates or make_candidates()
                _, improved = trial(candidates[i], CANDIDATE_NAMES[i])
                tried, misses = tried + 1, 0 if improved else misses + 1
            return done()

        if fixed(self.order[: cfg.lead]):
            return
        aimed_tried = 0
        while aimed_tried < cfg.aimed and not done():
            base, seen = best_so_far() if cfg.chain == "best" else (delta, outcome)
            aimed = targeted(base, seen)
            if np.array_equal(aimed, base):  # nothing wrong to aim at (an unclean press)
                break
            delta, aimed_tried = aimed, aimed_tried + 1
            outcome, improved = trial(aimed, f"aimed {aimed_tried}")
            tried, misses = tried + 1, 0 if improved else misses + 1
        if not done():
            fixed(self.order[cfg.lead :])


def _within_reach(finger_of_key: np.ndarray, tips: np.ndarray, key_points: np.ndarray) -> np.ndarray:
    """Returns (88,) bool: the keys whose planned finger's tip is within REACH_DY to the side of
    and REACH_DZ above the key's press point (False for keys no finger is planned for)."""
    out = np.zeros(len(finger_of_key), dtype=bool)
    keys = np.flatnonzero(finger_of_key >= 0)
    tip = tips[finger_of_key[keys]]
    out[keys] = (np.abs(tip[:, 1] - key_points[keys, 1]) <= REACH_DY) & (tip[:, 2] - key_points[keys, 2] <= REACH_DZ)
    return out


def _hand_slice(hand: int) -> slice:
    return slice(hand * N_HAND_ACTUATORS, (hand + 1) * N_HAND_ACTUATORS)


def _settled(goal, planned, active, depth, firm_enough: float) -> bool:
    """Returns True when one hand's outcome needs no search: every planned due key down, no key
    down that is not due, and the press firm and clean (mean depth of the planned keys minus the
    deepest key not due at least `firm_enough`). A due key with no finger in the plan cannot be
    fixed by a correction and does not count; nor, with `reach`, does one out of one step's reach
    (the caller leaves it out of `planned`)."""
    if np.any(planned & ~active) or np.any(active & ~goal):
        return False
    firm = depth[planned].mean() if planned.any() else 1.0
    return firm - (depth[~goal].max() if (~goal).any() else 0.0) >= firm_enough


def _score(goal: np.ndarray, active: np.ndarray, depth: np.ndarray) -> tuple[float, float]:
    """Returns (score, F1) of one hand's keys: F1 plus 0.2 × (mean depth of the due keys − the
    deepest key not due), so that among equal F1 the firmer, cleaner press wins."""
    tp, fp, fn = np.sum(goal & active), np.sum(~goal & active), np.sum(goal & ~active)
    f1 = 1.0 if tp + fp + fn == 0 else 2 * tp / (2 * tp + fp + fn)
    shaping = (depth[goal].mean() if goal.any() else 1.0) - (depth[~goal].max() if (~goal).any() else 0.0)
    return f1 + 0.2 * shaping, f1
