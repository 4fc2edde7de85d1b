# The tuning constants of config/ccot_paper.yaml (its tuning_file): C-COT without ECO's options.
# Entries not here keep config/tuning.yaml's values.
ccot:
  projection: false          # full fused channels, no factorized convolution
  sample_space: lowest_prior # N samples, the lowest prior weight replaced
  init_cg_iter: 100          # C-COT's first-frame CG iterations
