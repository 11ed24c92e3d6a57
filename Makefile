# Quick start: `make run` (sets up and runs the default job), `make test` (sets up and runs the tests).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup run test lint bench mutation scaling docs clean baselines tour-sweep lambda-sweep train train-many goals goal-table extend curve table1 table1-tight fig4 floorplans floorplans-heldout table2 table2-eval headroom results

$(BIN)/l2e: pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c constraints.txt -e '.[dev]'
	touch $(BIN)/l2e

# Foxglove's and Lichtblick's decoding libraries, for the test that reads the logs as a viewer does
VIEWER_MODULES := tests/viewer/node_modules/.package-lock.json
$(VIEWER_MODULES): tests/viewer/package-lock.json
	@if command -v npm >/dev/null; then npm ci --prefix tests/viewer --no-audit --no-fund --silent; \
	else echo "npm not found: the viewer decoding test will skip"; fi

setup: $(BIN)/l2e $(VIEWER_MODULES)

run: setup
	$(BIN)/l2e launch

lint: setup
	$(BIN)/ruff check l2e tests bench
	$(BIN)/ruff format --check l2e tests bench
	$(BIN)/lint-imports

# The suite in two pytest-xdist workers (docs/testing.md): 5-6 min instead of 10-11 on 2 cores.
# PYTEST_WORKERS=0 runs it in one process.
PYTEST_WORKERS ?= 2
test: lint
	$(BIN)/pytest -n $(PYTEST_WORKERS)

bench: setup
	$(BIN)/python bench/learner_speed.py
	$(BIN)/python bench/transport_speed.py
	$(BIN)/python bench/sim_speed.py
	$(BIN)/python bench/decision_speed.py
	$(BIN)/python bench/tour_solvers.py
	$(BIN)/python bench/tour_why.py

# docs/testing.md: cosmic-ray's mutation score per core module, on a seeded sample of 120 mutants
# of each (a module with fewer runs whole; MUTATION_SAMPLE=0 runs every mutant, about 11 h on 2
# cores). Resumable: a cut run goes on where it stopped.
# make mutation [MUTATION_MODULES="l2e/explore/planners.py"] [MUTATION_SAMPLE=0]
MUTATION_MODULES ?=
MUTATION_SAMPLE ?= 120
mutation: setup
	$(BIN)/pip install -q -c constraints.txt -e '.[dev,mutation]'
	$(BIN)/python tools/mutation.py --sample $(MUTATION_SAMPLE) $(MUTATION_MODULES)

# docs/scaling.md: actors in network namespaces (needs root: sudo make scaling)
scaling: setup
	$(BIN)/python bench/scaling.py

docs: setup
	$(BIN)/l2e homes --render-all docs/

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache

# Baseline table and plots of docs/baselines.md
baselines: setup
	$(BIN)/l2e bench --homes all --planners $(RULES) --seeds 10 --out runs/baselines
	$(BIN)/l2e bench --homes large --planners $(RULES) --seeds 3 --out runs/baselines_large
	$(BIN)/l2e bench --homes "plans:../shared/maps/floorplans#heldout" --planners $(RULES) --seeds 1 --out runs/baselines_plans
	$(BIN)/l2e bench --homes large --planners nf,nfig,tour --seeds 1 --budget-scale 6 --out runs/baselines_large_long

# The tour planner's detour weight, on training homes (never the suite's seeds): six large
# generated homes and six of the default generator
TOUR_SWEEP_HOMES = $(subst $(space),$(comma),$(foreach k,0 1 2 3 4 5,large-seed:100000$(k)) $(foreach k,0 1 2 3 4 5,generated:500$(k)))
tour-sweep: setup
	$(BIN)/l2e bench --homes $(TOUR_SWEEP_HOMES) --planners nfig,tour:0.25,tour:0.5,tour:1,tour:2,tour:inf --seeds 0-1 --out runs/tour_sweep

# The NF+IG lambda sweep of docs/baselines.md
lambda-sweep: setup
	$(BIN)/l2e bench --homes all --planners nfig --lambdas 0.5,1,2,5,10,20,50 --seeds 6 --out runs/lambda_sweep

# docs/results.md, step by step (wall-clock times there). RUN is the shipped policy's training run
# (deploy/$(RUN).yaml, or deploy/experiments/$(RUN).yaml for the other runs of docs/results_log.md);
# CKPT the checkpoint that model selection picks from it.
RUN ?= train_mix_plans
config = $(firstword $(wildcard deploy/$(1).yaml deploy/experiments/$(1).yaml) deploy/$(1).yaml)
CKPT ?= runs/$(RUN)/best.pt
# every table's planners: the four baselines and the policy sampled at its picked temperature, as
# trained (T 1) and greedy
BASELINES := nf,ig,nfig,rs
# every rule-based planner, the tour planner included (docs/baselines.md); Tables I and II still
# compare against BASELINES, as they were measured (#26 regenerates them against RULES)
RULES := $(BASELINES),tour
PLANNERS = $(BASELINES),l2e:$(CKPT),l2e@1:$(CKPT),l2e-greedy:$(CKPT)
# start seeds per home for Tables I and II (0..SEEDS-1); 20 narrows the intervals about 1.4x
SEEDS ?= 10
PICK = --home furnished_home_2 --seeds 8 --last 24 --temperatures 1,0.5,0.3
# the distributed training run, then model selection on furnished_home_2 (sampled, seeds 1000-1007,
# each snapshot ranked with its neighbours), then its sampling temperature (seeds 1008-1023)
train: setup
	$(BIN)/l2e launch $(call config,$(RUN)) --run-id $(RUN)
	$(BIN)/l2e pick-epoch runs/$(RUN) $(PICK)

table1: setup
	$(BIN)/l2e bench --homes all --planners $(PLANNERS) --seeds $(SEEDS) --out runs/table1

# the same comparison with half the budgets, where the baselines leave area unexplored
table1-tight: setup
	$(BIN)/l2e bench --homes all --planners $(PLANNERS) --seeds $(SEEDS) --budget-scale 0.5 --out runs/table1_tight

fig4: setup
	$(BIN)/l2e inspect runs/$(RUN) --plot docs/results/fig4.png --baselines runs/table1/episodes.json

floorplans: setup
	$(BIN)/l2e bench --homes ../shared/maps/floorplans --planners $(PLANNERS) --seeds 1 --out runs/floorplans

# the half of the floor plans that deploy/train_mix_plans.yaml (and deploy/experiments/) never trains
# in (a hash of the name)
# (PLAN_SEEDS=0-2: three start seeds per plan, the measure of the summary in docs/results.md)
PLAN_SEEDS ?= 1
floorplans-heldout: setup
	$(BIN)/l2e bench --homes "plans:../shared/maps/floorplans#heldout" --planners $(PLANNERS) --seeds $(PLAN_SEEDS) --out runs/floorplans_heldout

# how much of each home there is to explore: the baselines with four times the budgets
headroom: setup
	$(BIN)/l2e bench --homes all --planners $(RULES) --seeds 3 --budget-scale 4 --out runs/headroom

# Table II: the shipped config (deploy/$(RUN).yaml) without pretraining, without entropy, with the
# paper's start (NF demonstrations, fresh heads, no critic warm-up), with fresh heads alone (NF+IG
# still demonstrates) and without the critic warm-up alone, each trained and selected the
# same way, against the full run (trained first if runs/$(RUN)/best.pt is missing); all sampled as
# trained (T 1) on Table I's seeds and on the held-out floor plans. An ablation whose best.pt
# exists is not trained again, and one with a checkpoint resumes from it, so a make table2 cut
# short goes on where it stopped. The previous round's ablation of
# the paper's algorithm: make table2 RUN=train_mix_switch ABLATIONS="train_mix_no_pretrain train_mix_no_entropy"
# LAUNCH_SET passes overrides to each launch, e.g. LAUNCH_SET="--set learner.threads=1" to leave a
# core to other work (threads change the speed, not what is trained)
LAUNCH_SET ?=
ABLATIONS ?= $(RUN)_no_pretrain $(RUN)_no_entropy $(RUN)_paper_start $(RUN)_fresh_heads $(RUN)_no_warmup
comma := ,
empty :=
space := $(empty) $(empty)
TABLE2_PLANNERS = $(subst $(space),$(comma),$(foreach a,$(RUN) $(ABLATIONS),l2e@1:runs/$(a)/best.pt))
table2: setup
	test -f runs/$(RUN)/best.pt || $(MAKE) train RUN=$(RUN)
	$(MAKE) train-many RUNS="$(ABLATIONS)"
	$(MAKE) table2-eval

# train and select each of RUNS in turn (configs as for make train): a run whose best.pt exists is
# skipped, one with a checkpoint resumes from it, so a chain cut short by the end of a sitting goes
# on with the same command, e.g. the three seeds of a config:
# make train-many RUNS="train_mix_plans_tour train_mix_plans_tour_seed1 train_mix_plans_tour_seed2"
train-many: setup
	for c in $(foreach a,$(RUNS),$(call config,$(a))); do \
	  a=$$(basename $$c .yaml); \
	  test -f runs/$$a/best.pt && { echo "runs/$$a/best.pt: trained already"; continue; }; \
	  r=$$(test -f runs/$$a/checkpoint.pt && echo --resume); \
	  $(BIN)/l2e launch $$c --run-id $$a --quiet $$r $(LAUNCH_SET) && \
	  $(BIN)/l2e pick-epoch runs/$$a $(PICK) || exit 1; \
	done

table2-eval: setup
	$(BIN)/l2e bench --homes all --seeds $(SEEDS) --out runs/table2 --planners $(BASELINES),$(TABLE2_PLANNERS)
	$(BIN)/l2e bench --homes "plans:../shared/maps/floorplans#heldout" --seeds 1 --out runs/table2_heldout --planners $(BASELINES),$(TABLE2_PLANNERS)

# #26's goal table for a config's three training seeds (GOAL_RUNS, trained with make train-many):
# each policy, sampled at its picked temperature, on the built-in homes at the paper's and at half
# budgets, on the held-out plans, on the large suite with six times its budgets (T90 and AUC:
# at 1x no rule reaches 90 %), and with the wide and lidar sensors at budgets where the rules do not
# map the homes (SENSOR_SCALE); the rules' episodes come from make baselines where they were played
# on the same seeds and budgets. Then the table over the seeds (runs/goals/table.md).
# GOAL_SET passes overrides to every bench, the rules' included: make baselines played them with
# the defaults, so with GOAL_SET (or where make baselines has not run) they are played here, e.g.
# make goals GOAL_RUNS="train_mix_plans_attention_hold_path_defaults ..." GOAL_SET="--set sim.progress_along_path=true"
GOAL_RUNS ?= train_mix_plans_tour train_mix_plans_tour_seed1 train_mix_plans_tour_seed2
# how each is played: l2e (as trained, re-deciding every second), l2e-better or l2e-hold (its goal kept)
GOAL_PLANNER ?= l2e
GOAL_POLICY_LIST = $(foreach a,$(GOAL_RUNS),$(GOAL_PLANNER):runs/$(a)/best.pt)
GOAL_POLICIES = $(subst $(space),$(comma),$(GOAL_POLICY_LIST))
# played beside them and tabulated apart: the policy shipped before (one run of its config)
GOAL_REFERENCE ?= l2e:l2e/checkpoints/l2e_default.pt
# (GOAL_RUNS= with a GOAL_REFERENCE plays the reference alone, e.g. an earlier policy played another way)
GOAL_PLAYED = $(subst $(space),$(comma),$(strip $(GOAL_POLICY_LIST) $(GOAL_REFERENCE)))
GOAL_OUT ?= runs/goals
SENSOR_SCALE ?= 0.25
GOAL_SET ?=
# GOAL_RULES: a folder of the rules' episodes for every goal bench, played once by make goal-rules
# with the same GOAL_SET (their episodes are deterministic), so that each config's seeds are
# played alone: make goal-rules GOAL_SET=... GOAL_RULES=runs/goal_rules_path, then make goals with
# the same two
GOAL_RULES ?=
# the planners of one goal bench ($(3): its name): the policies with GOAL_RULES' episodes of it;
# else with make baselines' episodes ($(1)) and the rules that it lacks ($(2), may be empty); or,
# with GOAL_SET or without that file, every rule played here
goal_planners = $(if $(GOAL_RULES),--planners $(GOAL_PLAYED) --include $(GOAL_RULES)/$(3)/episodes.json,$(if $(and $(1),$(wildcard $(1)),$(if $(GOAL_SET),,y)),--planners $(if $(2),$(2)$(comma))$(GOAL_PLAYED) --include $(1),--planners $(RULES)$(comma)$(GOAL_PLAYED)))
# each goal bench's homes and budgets, by name (the rules and the policies play the same ones)
GOAL_BENCH_homes = --homes all --seeds $(SEEDS)
GOAL_BENCH_tight = --homes all --seeds $(SEEDS) --budget-scale 0.5
GOAL_BENCH_plans = --homes "plans:../shared/maps/floorplans\#heldout" --seeds 1
GOAL_BENCH_large = --homes large --seeds 1 --budget-scale 6
GOAL_BENCH_wide = --homes all --seeds $(SEEDS) --sensor wide --budget-scale $(SENSOR_SCALE)
GOAL_BENCH_lidar = --homes all --seeds $(SEEDS) --sensor lidar --budget-scale $(SENSOR_SCALE)
goals: setup
	$(BIN)/l2e bench $(GOAL_BENCH_homes) $(call goal_planners,runs/baselines/episodes.json,,homes) $(GOAL_SET) --out $(GOAL_OUT)/homes
	$(BIN)/l2e bench $(GOAL_BENCH_tight) $(call goal_planners,,,tight) $(GOAL_SET) --out $(GOAL_OUT)/tight
	$(BIN)/l2e bench $(GOAL_BENCH_plans) $(call goal_planners,runs/baselines_plans/episodes.json,,plans) $(GOAL_SET) --out $(GOAL_OUT)/plans
	$(BIN)/l2e bench $(GOAL_BENCH_large) $(call goal_planners,runs/baselines_large_long/episodes.json,ig,large) $(GOAL_SET) --out $(GOAL_OUT)/large
	$(BIN)/l2e bench $(GOAL_BENCH_wide) $(call goal_planners,,,wide) $(GOAL_SET) --out $(GOAL_OUT)/wide
	$(BIN)/l2e bench $(GOAL_BENCH_lidar) $(call goal_planners,,,lidar) $(GOAL_SET) --out $(GOAL_OUT)/lidar
	$(MAKE) goal-table

# the rules' episodes of every goal bench, with GOAL_SET, into GOAL_RULES, the long large suite last
# (WORKERS: bench workers, e.g. 1 under nice to fill the core a training run leaves idle)
WORKERS ?=
goal-rules: setup
	test -n "$(GOAL_RULES)" || { echo "make goal-rules needs GOAL_RULES=FOLDER" >&2; exit 2; }
	$(foreach b,homes plans tight wide lidar large,$(BIN)/l2e bench $(GOAL_BENCH_$(b)) --planners $(RULES) $(GOAL_SET) $(if $(WORKERS),--workers $(WORKERS)) --out $(GOAL_RULES)/$(b) &&) true

goal-table: setup
	$(if $(GOAL_POLICIES),$(BIN)/python -m l2e.evaluation.training_seeds --policies $(GOAL_POLICIES) --homes $(GOAL_OUT)/homes/episodes.json --tight $(GOAL_OUT)/tight/episodes.json --plans $(GOAL_OUT)/plans/episodes.json --large $(GOAL_OUT)/large/episodes.json --sensor wide=$(GOAL_OUT)/wide/episodes.json --sensor lidar=$(GOAL_OUT)/lidar/episodes.json --out $(GOAL_OUT)/table.md)
	$(if $(GOAL_REFERENCE),$(BIN)/python -m l2e.evaluation.training_seeds --policies $(GOAL_REFERENCE) --homes $(GOAL_OUT)/homes/episodes.json --tight $(GOAL_OUT)/tight/episodes.json --plans $(GOAL_OUT)/plans/episodes.json --large $(GOAL_OUT)/large/episodes.json --sensor wide=$(GOAL_OUT)/wide/episodes.json --sensor lidar=$(GOAL_OUT)/lidar/episodes.json --out $(GOAL_OUT)/reference.md)

# #26's learning curve: each of GOAL_RUNS trained on from its checkpoint to DECISIONS SAC decisions
# (replay, optimizers and epoch snapshots kept; best.pt, the goal table's policy, untouched), e.g.
# make extend DECISIONS=19200, then 38400 and 76800 (2x, 4x, 8x; a cut run resumes with the same
# command); then make curve plays the snapshots at CURVE_POINTS against the rules (runs/curve).
# DECISIONS counts the config's schedule.sac_env_steps: the hold config's 1x is 96,000 env steps
# (CURVE_BASE=96000 DECISIONS=192000 CURVE_POINTS=96000,192000); one below what a run has trained
# is refused (exit 2), not run as a resume that trains nothing
DECISIONS ?= 19200
CURVE_POINTS ?= 9600,19200
CURVE_BASE ?= 9600
extend: setup
	for c in $(foreach a,$(GOAL_RUNS),$(call config,$(a))); do \
	  a=$$(basename $$c .yaml); \
	  $(BIN)/l2e launch $$c --run-id $$a --quiet --resume --set schedule.sac_env_steps=$(DECISIONS) $(LAUNCH_SET) || exit 1; \
	done

curve: setup
	$(BIN)/python -m l2e.evaluation.learning_curve --runs $(subst $(space),$(comma),$(foreach a,$(GOAL_RUNS),runs/$(a))) --points $(CURVE_POINTS) --base $(CURVE_BASE) --baselines runs/baselines/episodes.json --out runs/curve
	cp runs/curve/curve.png docs/results/learning_curve.png

# the paper's protocol (furnished_home_2 only), and variants: make train RUN=train_fh2_switch, then
# make table1 floorplans RUN=train_fh2_switch

results: train table1 table1-tight fig4 floorplans floorplans-heldout headroom table2
