# Training budgets of the DART K = 8 table (benchmarks/results/grid/, the committed table): the 150-song pool
# collected with 8 rollouts per song and DART's clean labels (5% executed noise; 1,200 episodes,
# 609k frames, 69 min on two Intel cores), the best offline recipe benchmarks/data_recipe.py found
# at 150 songs. Each song count trains on the first N songs' episodes of the one dataset, so the
# subsets are nested. BC-MLP trains 30k steps x 1024 (30.7M samples; both 150-song seeds peaked at
# 25k-30k steps in data_recipe_150_k8*.json), about 10 min per cell at 52k samples/s (bf16 on AMX);
# BeT and DP-T as in grid_cpu_dart.yaml. Regenerate with:
#   rp1m-bench collect --songs 150 --rollouts 8 --expert expert:firm=0.95 --dart-noise 0.05 --root runs/dart150_k8/rp1m
#   rp1m-bench benchmark --budgets configs/grid_cpu_dart_k8.yaml --root runs/dart150_k8/rp1m --no-collect \
#       --policies bc-mlp bet dp-t --songs 12 25 50 100 150 --results benchmarks/results/grid
# (the committed dataset was collected at 6af4334, whose default `expert` settled at firmness 0.95; today's
# default is 0.8. Physics bits differ across CPU models, so only an Intel Xeon like the one that collected it
# can hope to reproduce its content hash 892442dc…; `rp1m-bench benchmark` refuses to mix cells of two datasets.
# Checked 2026-12-18 on an Intel Xeon at code 2703e75: this collect gave the same content hash.)
bc-mlp:
  steps: 30000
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
