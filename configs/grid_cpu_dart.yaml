# Training budgets of the DART table (benchmarks/results/grid_dart_k4/): the 150-song pool collected
# with 4 rollouts per song and DART's clean labels (5% executed noise), the recipe
# benchmarks/data_recipe.py found best at 12 songs. BC-MLP trains 20k steps x 1024 (20M samples;
# its 12-song curve flattens near there); DP-T 2,000 steps x 1024 (2.05M samples, about 35 min on
# two cores), warming up over its first 10%; BeT 2,000 steps x 512 (1.02M samples, about 11 min per
# cell at its measured 1,600 samples/s). Regenerate with:
#   rp1m-bench collect --songs 150 --rollouts 4 --expert expert --dart-noise 0.05 --root runs/dart150/rp1m
#   rp1m-bench benchmark --budgets configs/grid_cpu_dart.yaml --root runs/dart150/rp1m --no-collect \
#       --policies dp-t bc-mlp bet --songs 150 12 --results benchmarks/results/grid_dart_k4
bc-mlp:
  steps: 20000
  seeds: [0, 1]
bet:
  steps: 2000
  batch_size: 512
  seeds: [0]
dp-t:
  steps: 2000
  batch_size: 1024
  seeds: [0]
  overrides: {lr_warmup_steps: 200}   # the config's 1,000 would be half of this run
