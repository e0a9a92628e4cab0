# BC-MLP (RP1M, CoRL 2024): 3×512 MLP with LayerNorm and ELU, MSE on actions.
n_obs_steps: 1
horizon: 1
n_action_steps: 1
hidden_dims: [512, 512, 512]
batch_size: 1024
optimizer: adam
lr: 1.0e-4
