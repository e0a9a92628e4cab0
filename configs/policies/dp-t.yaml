# Diffusion Policy, transformer noise network (Chi et al. 2023), RP1M's settings.
n_obs_steps: 1
horizon: 4
n_action_steps: 4
n_layer: 8
n_head: 4
n_emb: 156
p_drop_emb: 0.0
p_drop_attn: 0.3
num_train_timesteps: 100
beta_schedule: squaredcos_cap_v2
prediction_type: epsilon
clip_sample: true
inference: ddpm
inference_steps: 100
ema_power: 0.75
goal_window: 0           # > 0: the goal in each hand's frame, this many keys either side (not the paper's)
batch_size: 1024
optimizer: adamw
lr: 1.0e-3
weight_decay: 1.0e-4
betas: [0.9, 0.95]
lr_warmup_steps: 1000
lr_scheduler: cosine
grad_clip_norm: 0.0      # 0: no clipping
