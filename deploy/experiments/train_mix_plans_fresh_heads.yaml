# Table II, one start change alone: deploy/train_mix_plans.yaml with fresh heads after BC (only the
# encoder is kept, Sec. II-E) and so no critic warm-up, but NF+IG still demonstrates. Against the
# full run it measures keeping the cloned head; against the paper's start, the expert.
# `l2e launch deploy/experiments/train_mix_plans_fresh_heads.yaml --run-id train_mix_plans_fresh_heads`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_fresh_heads
learner:
  bc: {keep_policy_head: false}
  sac: {critic_warmup_updates: 0}
