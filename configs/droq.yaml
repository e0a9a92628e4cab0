# OT-DroQ specialists, RP1M's hyperparameters (DroQ: Hiraoka et al. 2022; RP1M, CoRL 2024).
hidden_dims: [256, 256, 256]
activation: gelu
critic_dropout: 0.01
critic_layer_norm: true
num_critics: 2
discount: 0.88
actor_lr: 3.0e-4
critic_lr: 3.0e-4
temperature_lr: 3.0e-4
init_temperature: 1.0
target_entropy_scale: 0.5   # target entropy = -scale * action_dim (robopianist-rl's default)
batch_size: 256
buffer_size: 1000000
warmup_steps: 5000
update_interval: 2          # one gradient update every 2 environment steps
tau: 0.05                   # target network EMA
precision: auto             # bf16 matmuls (float32 weights) where the CPU has AMX; fp32 otherwise
compile: true               # torch.compile the update's losses (falls back to eager without a C++ compiler)
