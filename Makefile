# Quick start: `make run` (sets up and runs the default job), `make test` (sets up and runs the tests).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup run test lint bench docs clean baselines lambda-sweep train table1 table1-tight fig4 floorplans train-mix table1-mix floorplans-mix train-mix2 table1-mix2 floorplans-mix2 table2 results

$(BIN)/l2e: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	touch $(BIN)/l2e

setup: $(BIN)/l2e

run: setup
	$(BIN)/l2e launch

lint: setup
	$(BIN)/ruff check l2e tests bench
	$(BIN)/ruff format --check l2e tests bench

test: lint
	$(BIN)/pytest

bench: setup
	$(BIN)/python bench/learner_speed.py
	$(BIN)/python bench/transport_speed.py
	$(BIN)/python bench/sim_speed.py
	$(BIN)/python bench/decision_speed.py

docs: setup
	$(BIN)/l2e homes --render-all docs/

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache

# Baseline table and plots of docs/baselines.md
baselines: setup
	$(BIN)/l2e bench --homes all --planners nf,ig,nfig,rs --seeds 10 --out runs/baselines

# The NF+IG lambda sweep of docs/baselines.md
lambda-sweep: setup
	$(BIN)/l2e bench --homes all --planners nfig --lambdas 0.5,1,2,5,10,20,50 --seeds 6 --out runs/lambda_sweep

# docs/results.md, step by step (see the page for wall-clock times)
CKPT ?= runs/train_fh2_switch/best.pt
# the distributed training run (goal switches priced), then model selection on furnished_home_2
# (sampled, seeds 1000-1007, each snapshot ranked with its neighbours)
train: setup
	$(BIN)/l2e launch deploy/train_fh2_switch.yaml --run-id train_fh2_switch
	$(BIN)/l2e pick-epoch runs/train_fh2_switch --home furnished_home_2 --seeds 8 --last 24

table1: setup
	$(BIN)/l2e bench --homes all --planners nf,ig,nfig,rs,l2e:$(CKPT),l2e-greedy:$(CKPT) --seeds 10 --out runs/table1

# the same comparison with half the budgets, where the baselines leave area unexplored
table1-tight: setup
	$(BIN)/l2e bench --homes all --planners nf,ig,nfig,rs,l2e:$(CKPT),l2e-greedy:$(CKPT) --seeds 10 --budget-scale 0.5 --out runs/table1_tight

fig4: setup
	$(BIN)/l2e inspect runs/train_fh2_switch --plot docs/results/fig4.png --baselines runs/table1/episodes.json

floorplans: setup
	$(BIN)/l2e bench --homes ../shared/maps/floorplans --planners nf,ig,nfig,rs,l2e:$(CKPT),l2e-greedy:$(CKPT) --seeds 1 --out runs/floorplans

# the same training with every other episode in a generated home (docs/results.md)
MIX ?= runs/train_mix_switch/best.pt
train-mix: setup
	$(BIN)/l2e launch deploy/train_mix_switch.yaml --run-id train_mix_switch
	$(BIN)/l2e pick-epoch runs/train_mix_switch --home furnished_home_2 --seeds 8 --last 24

table1-mix: setup
	$(BIN)/l2e bench --homes all --planners nf,ig,nfig,rs,l2e:$(MIX),l2e-greedy:$(MIX) --seeds 10 --out runs/table1_mix

floorplans-mix: setup
	$(BIN)/l2e bench --homes ../shared/maps/floorplans --planners nf,ig,nfig,rs,l2e:$(MIX),l2e-greedy:$(MIX) --seeds 1 --out runs/floorplans_mix

# two episodes of three in generated homes (docs/results.md: better floor plans, worse homes)
MIX2 ?= runs/train_mix2_switch/best.pt
train-mix2: setup
	$(BIN)/l2e launch deploy/train_mix2_switch.yaml --run-id train_mix2_switch
	$(BIN)/l2e pick-epoch runs/train_mix2_switch --home furnished_home_2 --seeds 8 --last 24

table1-mix2: setup
	$(BIN)/l2e bench --homes all --planners nf,ig,nfig,rs,l2e:$(MIX2),l2e-greedy:$(MIX2) --seeds 10 --out runs/table1_mix2

floorplans-mix2: setup
	$(BIN)/l2e bench --homes ../shared/maps/floorplans --planners nf,ig,nfig,rs,l2e:$(MIX2) --seeds 1 --out runs/floorplans_mix2

# Table II was trained with the first config (deploy/train_fh2_v1.yaml): the full run and two ablations
table2: setup
	$(BIN)/l2e launch deploy/train_fh2_v1.yaml --run-id train_fh2_v1
	$(BIN)/l2e train --serial deploy/train_fh2_v1.yaml --name ablation_no_pretrain --no-pretrain --quiet
	$(BIN)/l2e train --serial deploy/train_fh2_v1.yaml --name ablation_no_entropy --no-entropy --quiet
	$(BIN)/l2e bench --homes all --seeds 0-4 --out runs/table2 --planners l2e:runs/train_fh2_v1/checkpoint.pt,l2e:runs/ablation_no_pretrain/checkpoint.pt,l2e:runs/ablation_no_entropy/checkpoint.pt

results: train table1 table1-tight fig4 floorplans table2
