# L2E started from the strongest rule: as deploy/experiments/train_mix_switch.yaml, but NF+IG demonstrates, the
# cloned policy head is kept (SAC starts from NF+IG's behaviour, not from a random head), and the
# first 1,000 SAC updates train the critics only, so the first policy steps follow learned values.
# This one with seed 2: how much does one training run vary?
# `l2e launch deploy/experiments/train_mix_from_nfig_seed2.yaml --run-id train_mix_from_nfig_seed2`
base: train_mix_from_nfig.yaml
run_name: train_mix_from_nfig_seed2
seed: 2
