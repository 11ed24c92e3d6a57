# As deploy/experiments/train_mix_from_nfig.yaml, but half of the generated homes are unfurnished: the floor
# plans the policy is judged on (HouseExpo) and the two empty built-in homes have no furniture, and
# a policy fine-tuned only among furniture drifted from NF+IG where there is none (docs/results.md).
# This one with seed 2: how much does one training run vary?
# `l2e launch deploy/experiments/train_mix_from_nfig_bare_seed2.yaml --run-id train_mix_from_nfig_bare_seed2`
base: train_mix_from_nfig_bare.yaml
run_name: train_mix_from_nfig_bare_seed2
seed: 2
