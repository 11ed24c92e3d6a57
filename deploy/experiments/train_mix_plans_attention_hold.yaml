# As deploy/experiments/train_mix_plans_attention.yaml (the attention scoring heads), but SAC learns
# at the decisions the robot makes (#26): the actors keep their goal until it is reached, gone or
# blacklisted (`actors.keep_goal: reached`, as `--planner l2e-hold` plays), and the seconds a goal
# was held join the decision before them (`learner.sac.merge_held_goal`): each transition goes
# from one decision to the next, its reward the discounted area of the seconds driven, gamma **
# seconds bootstrapping. Trained with `preferred` (train_mix_plans_attention_better.yaml) the
# policy's first choice still flipped from one second to the next; here no second is a decision
# unless the goal is done, and the critics' targets are the policy's value at the next decision,
# as it is played. A decision lasts about 15 s (a random policy in furnished_home_2: 19 in 300 s),
# so the schedule counts 10x the env steps and a tenth of an update per step: about 9,600 updates
# on 6,000-10,000 decisions, as the attention config's 9,600 on 9,600. The checkpoint records the
# rule, and `--planner l2e` plays it.
# Measured over its three seeds (2026-12-23, docs/results.md "Deciding only when the goal is done"):
# six large training homes at 6x, AUC 0.742 ± 0.048 (NF+IG 0.766); large suite at 6x, AUC
# -4.7 ± 15.5 % against the tour, median T90 -4.6 ± 26.5 % against NF+IG, 0 goal switches; at
# short budgets worse than the attention config: built-in homes -4.3 ± 3.3 %, held-out plans
# -7.8 ± 1.5 % against the best rule. No #26 goal met; not shipped.
# All three seeds trained on to 2x (192,000 env steps, `make extend ... DECISIONS=192000`,
# runs/hold2x{,_seed1,_seed2}): no clear gain and no goal met (suite AUC -3.7 ± 4.2 %, homes
# -2.8 ± 2.9 %, plans -7.4 ± 2.2 %; the learning curve -0.8 ± 5.6 % at 1x, -2.6 ± 3.5 % at 2x).
# Seed 2 trained on to 4x (384,000, runs/hold4x_seed2): homes -0.5 %, suite AUC -5.8 %, median
# T90 -30.2 %: worse on the large homes than at 2x (one seed).
# `make train-many RUNS="train_mix_plans_attention_hold train_mix_plans_attention_hold_seed1 train_mix_plans_attention_hold_seed2"`
base: train_mix_plans_attention.yaml
run_name: train_mix_plans_attention_hold
actors:
  keep_goal: reached
learner:
  sac: {merge_held_goal: true}
schedule:
  sac_env_steps: 96000
  epoch_env_steps: 2400    # 40 epochs, as the attention config's
  updates_per_step: 0.1
