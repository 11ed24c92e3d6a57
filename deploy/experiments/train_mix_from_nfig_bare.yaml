# As deploy/experiments/train_mix_from_nfig.yaml, but half of the generated homes are unfurnished: the floor
# plans the policy is judged on (HouseExpo) and the two empty built-in homes have no furniture, and
# a policy fine-tuned only among furniture drifted from NF+IG where there is none (docs/results.md).
# `l2e launch deploy/experiments/train_mix_from_nfig_bare.yaml --run-id train_mix_from_nfig_bare`
base: ../train_mix_plans.yaml
run_name: train_mix_from_nfig_bare
schedule:
  train_homes: [furnished_home_2, generated]
sim:
  generator: {unfurnished_probability: 0.5}
