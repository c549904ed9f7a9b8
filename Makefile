# `make test` and `make run` build their own virtual environment on first use.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: test test-fast run lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/python -m pytest

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

# `make run` keeps its log at $(RUN_DIR)/square.jsonl and says what to do with it.
RUN_DIR ?= runs
run: $(STAMP)
	@mkdir -p $(RUN_DIR)
	@$(BIN)/executive run missions/square.yaml --operator novice --log $(RUN_DIR)/square.jsonl; \
	status=$$?; \
	echo; \
	echo "The run's log is $(RUN_DIR)/square.jsonl. Next:"; \
	echo "  $(BIN)/executive inspect $(RUN_DIR)/square.jsonl"; \
	echo "  $(BIN)/executive inspect $(RUN_DIR)/square.jsonl --attempts"; \
	echo "  $(BIN)/executive inspect $(RUN_DIR)/square.jsonl --at 120"; \
	echo "  $(BIN)/executive report $(RUN_DIR)/square.jsonl -o $(RUN_DIR)/square.html"; \
	echo "(or 'source $(BIN)/activate' once, then 'executive ...')"; \
	exit $$status

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/executive bench missions/square.yaml
	$(BIN)/python benchmarks/decision_latency.py
	$(BIN)/python benchmarks/world_speed.py
	$(BIN)/python benchmarks/report_speed.py
	$(BIN)/python benchmarks/lookahead_parts.py

clean:
	rm -rf $(VENV) build *.egg-info mutants

# A mutation run over arbitration/ ([tool.mutmut] in pyproject.toml): about
# 7,000 mutants, more than two hours on 2 cores (the store's, which start
# PostgreSQL, the slowest); it resumes where it stopped, and `mutmut
# results` lists the survivors.
.PHONY: mutation
mutation: $(STAMP)
	$(BIN)/python -m pip install --quiet 'mutmut==3.8.1'
	$(BIN)/mutmut run

# -- evaluation (issue 6): EVALUATION.md from a sweep, the study and the bench --
# `make evaluate` is the full scale (100 campaigns of 4 missions, five
# operators, ~75 min on 2 cores, then 50 campaigns each of the unseen
# profiles and the ablation, ~25 min, then the horizons below, ~49 min, and
# the take-back's sweeps, ~1.5 min: about 150 min in all on shared cores, about
# 100 on idle ones);
# `make evaluate SEEDS=20 SIDE_SEEDS=10 H1=4 H2=4 H4=2 H8=2 HS_CAMPAIGNS=2
# HS4_CAMPAIGNS=1 HS_BUDGET=20` is a quick one. --resume extends what
# evaluation/square already holds instead of starting again.
SEEDS ?= 100
# lookahead on operator profiles written after it, and with each part off
SIDE_SEEDS ?= 50
P := tests/arbitration/data/unseen_profiles.yaml
UNSEEN := $(P):specialist,$(P):fast_learner,$(P):steady
UNSEEN_POLICIES := lookahead,principled,autonomous,operator,threshold:1,threshold:2,threshold:3
ABLATION := lookahead,lookahead:no-transfer,lookahead:no-practice,lookahead:no-information,lookahead:no-handoff,lookahead:no-fatigue
.PHONY: evaluate
evaluate: $(STAMP)
	$(BIN)/executive sweep missions/square.yaml --runs $(SEEDS) --campaign 4 --seed 0 \
		--operators novice,intermediate,expert,noisy,tired --out evaluation/square --resume --quiet
	$(BIN)/executive sweep missions/square.yaml --runs $(SIDE_SEEDS) --campaign 4 --seed 1 \
		--policies $(UNSEEN_POLICIES) --operators $(UNSEEN) --out evaluation/unseen --resume --quiet
	$(BIN)/executive sweep missions/square.yaml --runs $(SIDE_SEEDS) --campaign 4 --seed 2 \
		--policies $(ABLATION) --operators novice,intermediate,expert,noisy,tired \
		--out evaluation/ablation --resume --quiet
	$(MAKE) evaluate-horizons
	$(MAKE) evaluate-takeback
	$(BIN)/executive study --operators 200 --trials 20 --out evaluation/study > /dev/null
	$(BIN)/executive study --dataset missions/data/laptrain/laptrain.csv --out evaluation/study > /dev/null
	$(BIN)/executive bench missions/square.yaml --json > evaluation/bench.json
# the model store's figures on both backends (docs/fleet.md), given an empty
# PostgreSQL database: make evaluate PG_URL=postgresql://USER@HOST/DB
ifdef PG_URL
	$(BIN)/executive bench missions/square.yaml --stores --postgresql $(PG_URL) --json \
		> evaluation/bench_stores.json
endif
	$(BIN)/python -m executive.lab.evaluation evaluation EVALUATION.md

# -- horizons (issue 24): lookahead over campaigns of 1, 2, 4 and 8 missions --
# Every shipped operator and the unseen profiles, lookahead against principled,
# full, the myopic rule on its own model and every fixed policy, on a first seed
# set (horizons 1, 2, 4, 8) and a second (1, 2, 4); then the hindsight reference
# (`executive hindsight`) on the first set's 1- and 2-mission campaigns
# (HS_CAMPAIGNS campaigns of each operator) and 4-mission ones (HS4_CAMPAIGNS),
# at most HS_BUDGET replays each.
# Campaigns per horizon: H1, H2, H4, H8 (fewer the longer).
# The estimate, measured: a small run of this target (2, 2, 1, 1 campaigns,
# hindsight 1 campaign of 10 replays: 2,240 missions, 5.6 min on the 2 cores
# while other sweeps shared them) took 0.25 to 0.32 s a mission a worker
# (lookahead at 8 missions the most); a 2-mission sweep of all 72 policy and
# operator pairs on the cores alone, 0.14 s. At 0.27 s, the horizon sweeps
# below (14,976 missions) take about 34 min and the hindsight (about 6,600
# missions: a block move replays a whole campaign, a flip from its mission
# on) about 15 min: about 49 min in all (about 25 on idle cores).
# The sweeps above: 0.37 s a mission a worker in a sample of the main sweep
# on idle cores (the oracle's 2.0 s the most), about 55 min, and the side
# sweeps about 15 (their rows say 0.17 to 0.19 s); their rows' wall seconds
# say 100 min for the three when they were run. With the study and the
# bench, the whole `make evaluate` is about 100 min on 2 idle cores and
# about 150 on 2 cores shared as they were for these measurements.
# `make evaluate-horizons H1=2 H2=2 H4=1 H8=1 HS_CAMPAIGNS=1 HS4_CAMPAIGNS=1
# HS_BUDGET=10` is a quick one (HS_CAMPAIGNS must not exceed H1 or H2, nor
# HS4_CAMPAIGNS H4).
H1 ?= 16
H2 ?= 14
H4 ?= 10
H8 ?= 5
HS_CAMPAIGNS ?= 4
HS4_CAMPAIGNS ?= 2
HS_BUDGET ?= 50
HORIZON_DIR ?= evaluation/horizon
HORIZON_OPERATORS := novice,intermediate,expert,noisy,tired,$(UNSEEN)
HORIZON_POLICIES := lookahead,lookahead:no-practice+no-information,principled,full,autonomous,operator,threshold:1,threshold:2,threshold:3
HORIZON := $(BIN)/executive sweep missions/square.yaml --policies $(HORIZON_POLICIES) \
	--operators $(HORIZON_OPERATORS) --resume --quiet --no-plots
# -- the take-back (issue 24): lookahead's deadline on an operator whose trials
# now and then run many times their usual length (a profile of the tests' own,
# tests/arbitration/data/heavy_tailed.yaml), against the same policy without
# it, full and principled; campaigns of 1 and of 4 missions (about 90 s).
TB_CAMPAIGNS ?= 40
TB4_CAMPAIGNS ?= 10
TAKEBACK := $(BIN)/executive sweep missions/square.yaml \
	--policies lookahead,lookahead:no-takeback,full,principled \
	--operators tests/arbitration/data/heavy_tailed.yaml:heavy_tailed --seed 5 --no-plots \
	--resume --quiet
.PHONY: evaluate-takeback
evaluate-takeback: $(STAMP)
	$(TAKEBACK) --runs $(TB_CAMPAIGNS) --campaign 1 --out evaluation/takeback/heavy_tailed/K1
	$(TAKEBACK) --runs $(TB4_CAMPAIGNS) --campaign 4 --out evaluation/takeback/heavy_tailed/K4

.PHONY: evaluate-horizons
evaluate-horizons: $(STAMP)
	$(HORIZON) --seed 3 --campaign 1 --runs $(H1) --out $(HORIZON_DIR)/first/K1
	$(HORIZON) --seed 3 --campaign 2 --runs $(H2) --out $(HORIZON_DIR)/first/K2
	$(HORIZON) --seed 3 --campaign 4 --runs $(H4) --out $(HORIZON_DIR)/first/K4
	$(HORIZON) --seed 3 --campaign 8 --runs $(H8) --out $(HORIZON_DIR)/first/K8
	$(HORIZON) --seed 4 --campaign 1 --runs $(H1) --out $(HORIZON_DIR)/second/K1
	$(HORIZON) --seed 4 --campaign 2 --runs $(H2) --out $(HORIZON_DIR)/second/K2
	$(HORIZON) --seed 4 --campaign 4 --runs $(H4) --out $(HORIZON_DIR)/second/K4
	$(BIN)/executive hindsight $(HORIZON_DIR)/first/K1 --campaigns $(HS_CAMPAIGNS) \
		--budget $(HS_BUDGET) --quiet > /dev/null
	$(BIN)/executive hindsight $(HORIZON_DIR)/first/K2 --campaigns $(HS_CAMPAIGNS) \
		--budget $(HS_BUDGET) --quiet > /dev/null
	$(BIN)/executive hindsight $(HORIZON_DIR)/first/K4 --campaigns $(HS4_CAMPAIGNS) \
		--budget $(HS_BUDGET) --quiet > /dev/null
