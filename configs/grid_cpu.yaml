# Training budgets of the first benchmark table, one rollout per song (benchmarks/results/grid_1rollout/): what two CPU cores
# afford in a session, far below the paper's. Keys per policy: steps, batch_size (omitted: the
# policy config's), seeds, overrides (config values). Regenerate the table with:
#   rp1m-bench benchmark --budgets configs/grid_cpu.yaml --root runs/rp1m150v3 --rollouts 1 --workers 2 \
#       --results benchmarks/results/grid_1rollout
bc-mlp:
  steps: 3000
  seeds: [0, 1]
bet:
  steps: 800
  batch_size: 256
  seeds: [0]
dp-t:
  steps: 600
  batch_size: 256
  seeds: [0]
dp-u:
  steps: 100
  batch_size: 64
  seeds: [0]
  overrides: {lr_warmup_steps: 10}
