"""RP1M's four imitation-learning policies as a lerobot (0.4.4) third-party policy package.

lerobot's CLIs (`lerobot-train`, `lerobot-eval`, ...) call `register_third_party_plugins()`, which
imports every installed distribution named `lerobot_policy_*`; importing this package imports
`configuration_rp1m`, whose `@PreTrainedConfig.register_subclass` decorators make the policy
types `rp1m_bc_mlp`, `rp1m_bet`, `rp1m_dp_u` and `rp1m_dp_t` known to draccus (`--policy.type=`).
lerobot's factory then finds, by naming convention, the policy classes in `modeling_rp1m`
(`<Config class name minus "Config">Policy`) and the processor factories in `processor_rp1m`
(`make_<type>_pre_post_processors`).
"""

from lerobot_policy_rp1m.configuration_rp1m import (
    Rp1mBcMlpConfig,
    Rp1mBetConfig,
    Rp1mConfig,
    Rp1mDpTConfig,
    Rp1mDpUConfig,
)

POLICY_TYPES = {
    "rp1m_bc_mlp": "bc-mlp",
    "rp1m_bet": "bet",
    "rp1m_dp_u": "dp-u",
    "rp1m_dp_t": "dp-t",
}

__all__ = ["POLICY_TYPES", "Rp1mBcMlpConfig", "Rp1mBetConfig", "Rp1mConfig", "Rp1mDpTConfig", "Rp1mDpUConfig"]
