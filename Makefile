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

clean:
	rm -rf $(VENV) build *.egg-info

# -- evaluation (issue 6): EVALUATION.md from a sweep, the study and the bench --
# `make evaluate` is the full scale (100 campaigns of 4 missions, five
# operators, ~75 min on 2 cores, then 50 campaigns each of the unseen
# profiles and the ablation, ~25 min); `make evaluate SEEDS=20 SIDE_SEEDS=10`
# is a quick one. --resume extends what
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
