"""The goal in each hand's frame: which keys near the hand are due, for a policy's input.

The flat observation names keys by their absolute number, so the same finger motion at another
place on the keyboard is a different input to a network. These features re-index the goal (and the
keys' state) around each hand: the keys `window` either side of the key nearest the hand's
fingertips, the pitch class of that key (the black keys' pattern), and the fingertips' offsets from
it along the keyboard. A policy appends them to the normalized observation (`goal_window` > 0).
"""

from __future__ import annotations

import torch
from robopianist.models.piano import piano_constants
from torch import nn

from rp1m_bench.env.observation import LOOKAHEAD, STATE_DIM, observation_layout
from rp1m_bench.env.scene import key_press_points
from rp1m_bench.music.goals import NUM_KEYS

# m between white keys' centres on robopianist's piano (the offsets' unit)
WHITE_KEY_PITCH = piano_constants.WHITE_KEY_WIDTH + piano_constants.SPACING_BETWEEN_WHITE_KEYS
# observation.state: both hands' joint positions, then 2 x 5 fingertips x (x, y, z)
_JOINTS = sum(part.stop - part.start for name, part in observation_layout().items() if name.endswith("joints_pos"))


class HandFrameGoal(nn.Module):
    """Maps raw policy observations (..., 1144: state then environment state) to hand-frame
    features (..., `size`): per hand (right, left), the goal of the 2 * window + 1 keys around it
    for the 11 goal steps and those keys' state, in [-1, 1] (0 beyond the keyboard), the pitch
    class of its centre key (one-hot) and its 5 fingertips' offsets from that key in white keys."""

    def __init__(self, window: int, key_y: torch.Tensor) -> None:
        super().__init__()
        if window < 1:
            raise ValueError(f"goal_window must be at least 1 key either side, got {window}")
        self.window = window
        self.register_buffer("key_y", torch.as_tensor(key_y, dtype=torch.float32), persistent=False)
        self.register_buffer("span", torch.arange(-window, window + 1), persistent=False)
        self.size = 2 * ((LOOKAHEAD + 2) * (2 * window + 1) + 12 + 5)

    def forward(self, raw: torch.Tensor) -> torch.Tensor:
        lead = raw.shape[:-1]
        raw = raw.reshape(-1, raw.shape[-1])
        tips_y = raw[:, _JOINTS:STATE_DIM].reshape(-1, 2, 5, 3)[..., 1]  # (B, hand, finger)
        env = raw[:, STATE_DIM:]
        keys = env[:, :NUM_KEYS]  # key state in [0, 1]
        goal = env[:, NUM_KEYS + 1 :].reshape(-1, LOOKAHEAD + 1, NUM_KEYS + 1)[..., :NUM_KEYS]
        rows = torch.cat([goal, keys[:, None]], dim=1)  # (B, 12, 88)
        centre = (tips_y.mean(-1, keepdim=True) - self.key_y).abs().argmin(-1)  # (B, hand)
        index = centre[..., None] + self.span  # (B, hand, 2w+1)
        inside = (index >= 0) & (index < NUM_KEYS)
        gathered = torch.gather(rows[:, None].expand(-1, 2, -1, -1), 3,
                                index.clamp(0, NUM_KEYS - 1)[:, :, None].expand(-1, -1, rows.shape[1], -1))
        window = torch.where(inside[:, :, None], 2 * gathered - 1, torch.zeros_like(gathered))
        pitch = nn.functional.one_hot(centre % 12, 12).to(raw.dtype)
        offsets = (tips_y - self.key_y[centre][..., None]) / WHITE_KEY_PITCH
        features = torch.cat([window.flatten(2), pitch, offsets], dim=-1).flatten(1)
        return features.reshape(*lead, self.size)


def hand_frame_goal(window: int) -> HandFrameGoal:
    """Returns the features for `window` keys either side, on robopianist's keyboard."""
    return HandFrameGoal(window, torch.as_tensor(key_press_points()[:, 1].copy()))
