# Training budgets for the table with BC-MLP's best measured recipe (its table, benchmarks/results/grid_handframe, fills cell by cell): the goal in
# each hand's frame (goal_window 12), two observation steps, lr 1e-3 with a cosine decay after 500
# warm-up steps, on a 150-song collection with 8 DART rollouts per song (5% executed noise). At 150 songs,
# 20k x 1024 of it on runs/r8 (MuJoCo 4.0.1, expert firm=0.95) gave ID 0.510 / OOD 0.242
# (benchmarks/results/bc_handframe_150_k8.json, seed 0) against
# 0.278 / 0.134 without the hand frame on the same frames (bc_obs2_150_k8_sleep.json). Its curve was still
# rising (0.498 at 15k, under a cosine decay over 20k). The table trains those measured 20k steps: 30k (a guess
# that a longer decay pays) ran at 4.5 steps/s per core (its progress bar) with two cells side by side (2026-12-21, AMD EPYC family
# 25), 1 h 50 min a cell, more than a session holds; 20k took 89.5 min per core beside another cell (train_samples_per_second in
# benchmarks/results/grid_handframe/cells/, slowed by a test run for part of it; plus scoring both splits),
# the 10 BC-MLP cells about 15 CPU-hours. Each cell resumes from its run folder and lands as it finishes.
# BeT takes the hand frame too: at 12 songs, 2k x 512 on the same frames, ID 0.322 / OOD 0.107 against 0.284 / 0.072 with
# the paper's inputs (bet_handframe_12_k8.json, bet_base_12_k8.json; one seed each, both still rising at 2k; 441 and 462
# samples/s on one core, about 40 min a 12-song run with its two evaluations). DP-T takes the hand frame too (a pilot at 12 songs,
# 1,500 x 1024: ID 0.146 / OOD 0.095 against 0.125 / 0.073 with the paper's inputs, dpt_{handframe,base}_12_k8.json, one seed
# each) and grid_cpu_dart_k8.yaml's budget (2k x 1024, 2.05M samples a cell).
# A new results folder: the table refuses cells of two datasets. Regenerate with (the expert: `expert`, collect's
# default under --dart-noise since e20bdf9; before it, this line collected with expert:noise=0.01, another dataset):
#   rp1m-bench collect --songs 150 --rollouts 8 --dart-noise 0.05 --root runs/r8_mj41/dart-k8/rp1m
#   rp1m-bench benchmark --budgets configs/grid_cpu_handframe.yaml --root runs/r8_mj41/dart-k8/rp1m --no-collect \
#       --policies bc-mlp bet dp-t --songs 12 25 50 100 150 --runs runs/grid_hf20 --results benchmarks/results/grid_handframe
# That table's dataset (its content_sha256, a hash of the files) reproduced only on AMD EPYC family 25 model 17 and
# only under the pyarrow of its day (README, dataset). A second table on the same recipe and budgets,
# benchmarks/results/grid_portable, is compared by data_sha256 (the values) and collected with --numerics portable
# (collect's default since fb50fc8), so that any x86-64 CPU with AVX2 and FMA whose collection has its data_sha256
# (grid_portable/table.json) can add cells:
#   rp1m-bench collect --songs 150 --rollouts 8 --dart-noise 0.05 --root runs/r8_portable/rp1m
#   rp1m-bench benchmark --budgets configs/grid_cpu_handframe.yaml --root runs/r8_portable/rp1m --no-collect \
#       --policies bc-mlp bet dp-t dp-u --songs 12 25 50 100 150 --runs runs/grid_portable --results benchmarks/results/grid_portable
bc-mlp:
  steps: 20000
  seeds: [0, 1]
  overrides: {lr: 1.0e-3, lr_scheduler: cosine, lr_warmup_steps: 500, n_obs_steps: 2, horizon: 2, goal_window: 12}
bet:
  steps: 2000
  batch_size: 512
  seeds: [0]
  overrides: {goal_window: 12}
dp-u:
  steps: 1000
  batch_size: 256
  seeds: [0]
  overrides: {lr_warmup_steps: 100, goal_window: 12}   # Chi's batch 256: 256k samples, an eighth of DP-T's 2.05M, so its row
  # is not sample-matched. The U-Net with the hand frame has 90.8M parameters (81.7M without); on 2 cores of AMD EPYC family
  # 25 model 1 it trains at ~41 samples/s in float32 (the cell records its rate), ~100 min plus scoring; 2M samples would be ~14 h
dp-t:
  steps: 2000
  batch_size: 1024
  seeds: [0]
  overrides: {lr_warmup_steps: 200, goal_window: 12}   # warm-up: the config's 1,000 would be half of this run
