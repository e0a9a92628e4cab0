# Training budgets for a machine with a GPU: the paper's batch sizes (each policy's config), many
# more steps than configs/grid_cpu.yaml, three seeds. The step counts are ours (the paper's are not
# in this project's summary of it): 100k steps × batch 1024 is ~100M samples per cell, several
# hundred epochs of the 150-song pool at 8 rollouts per song.
#   rp1m-bench benchmark --budgets configs/grid_gpu.yaml --root DATASET     (--device auto: CUDA when present)
# How long it takes on your machine, measured: .venv/bin/python benchmarks/gpu_recipe.py
bc-mlp:
  steps: 100000
  seeds: [0, 1, 2]
bet:
  steps: 100000
  seeds: [0, 1, 2]
dp-t:
  steps: 100000
  seeds: [0, 1, 2]
dp-u:
  steps: 100000
  seeds: [0, 1, 2]
