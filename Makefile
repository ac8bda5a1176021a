# make all  : virtual environment, install, run the campaigns, aggregate, render, figures, claims, report
# make test : virtual environment, install, test suite
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
ISAC := $(BIN)/isac
CAMPAIGNS := campaigns/flat_los.yaml campaigns/nlos.yaml campaigns/detector_pfa.yaml campaigns/detector_pd.yaml campaigns/detector_speed.yaml campaigns/cfar_compare.yaml campaigns/upa.yaml campaigns/multistatic.yaml campaigns/upa_offline.yaml campaigns/fusion.yaml campaigns/altitude_bias.yaml campaigns/altitude_mechanisms.yaml campaigns/load.yaml campaigns/load_agc.yaml campaigns/tracker_testbed.yaml
STAMP := $(VENV)/.installed

.PHONY: all test venv campaigns aggregate tex figures claims report bench clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,live,dask,fast]'
	touch $(STAMP)

venv: $(STAMP)

test: venv
	$(BIN)/python -m pytest

# each step prints its wall time: the shell function `el START NAME` prints "== NAME  seconds since START"
EL := el() { awk -v s=$$1 -v e=$$(date +%s.%N) -v n="$$2" 'BEGIN { printf "== %-10s %6.1f s\n", n, e - s }'; }
define timed
	@$(EL); start=$$(date +%s.%N); $(1); rc=$$?; el $$start "$(2)"; exit $$rc
endef

campaigns: venv
	$(call timed,$(ISAC) run $(CAMPAIGNS),run)

aggregate: campaigns
	$(call timed,$(ISAC) aggregate,aggregate)

tex: aggregate
	$(call timed,$(ISAC) render-tex --allow-missing,render-tex)

figures: campaigns
	$(call timed,$(ISAC) figures,figures)

# the paper's qualitative claims under each impairment profile, and the ideal-vs-testbed table
# (printed; also outputs/metrics/{claims,profiles}.{md,csv})
claims: aggregate
	$(call timed,$(ISAC) claims,claims)
	$(call timed,$(ISAC) signatures,signatures)

# one page of everything: outputs/report/index.html (and report.md)
report: claims figures tex
	$(call timed,$(ISAC) report,report)

# after the runs, the read steps two at a time (figures beside aggregate -> numbers files, claims;
# each step's output printed whole when it ends), then the report; the sub-makes take the runs as made
MADE := -o venv -o $(STAMP) -o live -o campaigns -o runs-beside
all: $(if $(filter beside,$(LIVE)),runs-beside,live campaigns)
	@$(MAKE) --no-print-directory $(MADE) -j2 -Otarget tex figures claims
	@$(MAKE) --no-print-directory $(MADE) -o aggregate -o tex -o figures -o claims report
	@echo "results: outputs/report/index.html (everything), outputs/metrics/ (tables), outputs/tex/ (numbers files), outputs/figures/ (PDF, PNG), outputs/runs/ (Parquet)"

# the latency campaign (\CAMPlat*): live runs (isac live, real processes, radio-time pace) into
# outputs/runs/latency/, before aggregate reads them; four at a time, each in its own quarter of
# the 640 ms CPI period (a CPI's work is at most ~70 ms here, so the streams never share the host)
LIVE_CAMPAIGN := campaigns/latency.yaml
LIVE_RUNS := $(ISAC) live $(LIVE_CAMPAIGN) --parallel 4
.PHONY: live runs-beside
live: venv
	$(call timed,$(LIVE_RUNS),live)
aggregate: live

# `make all LIVE=beside`: the live runs beside the batch campaigns, each on its own cores (taskset):
# the live runs on CPU 0, the batch on the others until the live runs end (which then hand the
# batch's processes every core), the live output in outputs/live.log. Measured: run + live 3:33 instead of 1:03 + 3:40 one after the other,
# with the live medians as alone but their tails a loaded host's (E2 p99 13.7-20.6 ms against
# 5.7-6.0 alone: the shared cache and the kernel's loopback work); the default runs them alone.
LIVE ?= alone
ifeq ($(filter $(LIVE),alone beside),)
$(error LIVE=$(LIVE): expected alone (the default) or beside)
endif
CPUS := $(shell nproc 2>/dev/null || echo 1)
runs-beside: venv
	@$(EL); mkdir -p outputs; s=$$(date +%s.%N); \
	if [ $(CPUS) -lt 2 ]; then echo "error: LIVE=beside needs 2 cores (nproc: $(CPUS))" >&2; exit 2; fi; \
	command -v taskset > /dev/null || { echo "error: LIVE=beside needs taskset (util-linux)" >&2; exit 2; }; \
	( taskset -c 0 sh -c '$(LIVE_RUNS)'; r=$$?; el $$s live; \
	  tree=$$$$; new=$$$$; while [ -n "$$new" ]; do new=$$(for p in $$new; do pgrep -P $$p; done); tree="$$tree $$new"; done; \
	  for p in $$tree; do taskset -a -p -c 0-$$(($(CPUS) - 1)) $$p > /dev/null 2>&1; done; exit $$r ) > outputs/live.log 2>&1 & lp=$$!; \
	taskset -c 1-$$(($(CPUS) - 1)) $(ISAC) run $(CAMPAIGNS); rc=$$?; el $$s run; \
	wait $$lp; lrc=$$?; grep -h '^== live' outputs/live.log; \
	if [ $$lrc -ne 0 ]; then tail -n 5 outputs/live.log; echo "error: the live runs failed (outputs/live.log)" >&2; exit $$lrc; fi; \
	exit $$rc

bench: venv
	$(ISAC) bench
	$(BIN)/python benchmarks/channel_stage.py

clean:
	rm -rf outputs/runs outputs/cache outputs/metrics outputs/tex outputs/figures outputs/report

# what follows a campaign target beyond `make all`: gather, render, draw, test the claims, report
define read_steps
	$(call timed,$(ISAC) aggregate,aggregate)
	$(call timed,$(ISAC) render-tex --allow-missing,render-tex)
	$(call timed,$(ISAC) figures,figures)
	$(call timed,$(ISAC) claims,claims)
	$(call timed,$(ISAC) signatures,signatures)
	$(call timed,$(ISAC) report,report)
endef

# beyond the paper (issue 21): several UAVs, a crossing pair, the resolution study, the canyon
# coverage grid, 50 random paths in each scene and the bistatic-angle sweep; 820 runs (6 min on 2 cores), not in
# `make all`; fills outputs/tex/{multi_uav,coverage}_numbers.tex and their
# figures, then the report
MULTI_CAMPAIGNS := campaigns/multi_uav.yaml campaigns/crossing.yaml campaigns/resolution.yaml campaigns/coverage.yaml campaigns/random_transits.yaml campaigns/random_transits_canyon.yaml campaigns/bistatic_angle.yaml
.PHONY: multi
multi: venv
	$(call timed,$(ISAC) run $(MULTI_CAMPAIGNS),multi)
	$(read_steps)

# beyond the paper (issue 22): one / two / three cells in the canyon and the flat scene, 1 and 4
# UAVs, ideal and testbed; 380 runs (6 min on 2 cores), not in `make all`; fills
# outputs/tex/multicell_numbers.tex and the figures multicell_gdop, multicell_cells, then the report
MULTICELL_CAMPAIGNS := campaigns/multicell.yaml campaigns/multicell_flat.yaml
.PHONY: multicell
multicell: venv
	$(call timed,$(ISAC) run $(MULTICELL_CAMPAIGNS),multicell)
	$(read_steps)

# issue 23 part 2: the signature-bearing runs (flat, canyon, deflation-rank sweep) under the ideal
# receiver, the testbed profile and each candidate mechanism profile; 324 runs (4 min on 2 cores),
# not in `make all`; prints the falsification table (outputs/metrics/falsification.md)
MECHANISM_CAMPAIGNS := campaigns/mechanisms_flat.yaml campaigns/mechanisms_canyon.yaml campaigns/mechanisms_rank.yaml campaigns/mechanisms_ladder.yaml
.PHONY: mechanisms
mechanisms: venv
	$(call timed,$(ISAC) run $(MECHANISM_CAMPAIGNS),mechanisms)
	$(call timed,$(ISAC) aggregate,aggregate)
	$(call timed,$(ISAC) signatures --candidates,falsification)

# placement / range-gate sweep (beyond the paper): 240 live runs, longer than 5 min, so not in `make all`
.PHONY: sweep
sweep: venv
	$(call timed,$(ISAC) run campaigns/placement_sweep.yaml,sweep)
	$(call timed,$(ISAC) aggregate,aggregate)
	$(call timed,$(ISAC) figures,figures)
