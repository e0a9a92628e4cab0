# BeT (Shafiullah et al. 2022) with RP1M's sizes: 64 k-means bins, minGPT 8 layers / 8 heads / 120 emb.
n_obs_steps: 5           # observation window the GPT attends over (one action per step)
horizon: 5
n_action_steps: 1
n_bins: 64
n_layer: 8
n_head: 8
n_embd: 120
dropout: 0.1
focal_gamma: 2.0
offset_loss_scale: 1.0
kmeans_samples: 100000   # k-means on a subsample of the normalized actions
kmeans_iters: 50
batch_size: 512
optimizer: adamw
lr: 1.0e-4
weight_decay: 0.1
betas: [0.9, 0.95]
grad_clip_norm: 0.0      # 0: no clipping
lr_warmup_steps: 0
lr_scheduler: constant
ema_power: 0.0           # no EMA
goal_window: 0           # > 0: the goal in each hand's frame, this many keys either side (not the paper's)
temperature: 1.0         # of the bin distribution when acting
