# Diffusion Policy, 1-D conditional U-Net (Chi et al. 2023), RP1M's settings.
n_obs_steps: 1
horizon: 4
n_action_steps: 4        # all 4 predicted actions are executed (obs 1: the chunk starts now)
down_dims: [256, 512, 1024]
diffusion_step_embed_dim: 256
kernel_size: 5
n_groups: 8
num_train_timesteps: 100
beta_schedule: squaredcos_cap_v2
prediction_type: epsilon
clip_sample: true
inference: ddpm          # the paper's mode; `ddim` with inference_steps 10 is the fast mode
inference_steps: 100
ema_power: 0.75
goal_window: 0           # > 0: the goal in each hand's frame, this many keys either side (not the paper's)
batch_size: 1024
optimizer: adamw
lr: 1.0e-4
weight_decay: 1.0e-6
betas: [0.95, 0.999]
lr_warmup_steps: 500
lr_scheduler: cosine
grad_clip_norm: 0.0      # 0: no clipping
