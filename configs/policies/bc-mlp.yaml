# BC-MLP (RP1M, CoRL 2024): 3×512 MLP with LayerNorm and ELU, MSE on actions.
n_obs_steps: 1
horizon: 1
n_action_steps: 1
hidden_dims: [512, 512, 512]
goal_window: 0           # > 0: the goal in each hand's frame, this many keys either side (not the paper's)
batch_size: 1024
optimizer: adam
lr: 1.0e-4
weight_decay: 0.0
betas: [0.9, 0.999]
grad_clip_norm: 0.0      # 0: no clipping
lr_warmup_steps: 0
lr_scheduler: constant
ema_power: 0.0           # no EMA
