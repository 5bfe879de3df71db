# orthosis-cli: reproduce the paper and test the tool.
# Everything runs in a local virtual environment (.venv) that the targets create.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= results
ORTHOSIS := $(BIN)/orthosis

.PHONY: all test test-fast lint format reproduce reproduce-full check-docs bench datasets clean venv fuzz soak plan-held-out

# The designs on the nonlinear plant (synthesize --objective viability): coarse (a 7 x 17 design grid,
# shorter searches: 95 s for both in a quiet fresh clone); DESIGN=fine designs on the default
# 13 x 33 grid with the shipped configs (about 5 minutes each on 2 cores).
DESIGN ?= coarse
ifeq ($(DESIGN),fine)
DESIGN_SET :=
else
DESIGN_SET := --set grid.knee_points=7 --set grid.hip_points=17 --set cma.max_generations=60 \
  --set cma.restarts=0 --set pareto.max_generations=8
endif
# The robust viability maps (P(viable) over model draws): coarse by default, ROBUST=fine for the
# 13 x 33 grid and 200 draws of configs/paper/robustness.yaml (about 40 s per controller on 2 cores).
ROBUST ?= coarse
# The MPC runs period by period (about 500 solves a run): coarse, every second level of each sweep (and 4
# repetitions, 50 draws, 25 pushes: 92 s here); ROBUST=fine, the compared controllers' sweeps (3 min 14 s).
ifeq ($(ROBUST),fine)
ROBUST_SET :=
MPC_ROBUST_SET :=
else
ROBUST_SET := --set map.grid.knee_points=7 --set map.grid.hip_points=17 --set map.draws=50
MPC_ROBUST_SET := $(foreach c,model sensor_noise torque_noise lag delay,--set criteria.$(c).levels=11) \
  --set criteria.sensor_noise.repetitions=4 --set criteria.torque_noise.repetitions=4 \
  --set criteria.identified.draws=50 --set criteria.pushes.runs=25
endif
# The savable map (orthosis savable, trajectory optimisation per start): coarse by default (a 5 x 9 grid
# over the same ranges), SAVABLE=fine for the 13 x 33 grid of configs/paper/savable.yaml (see
# docs/savable.md for its wall time).
SAVABLE ?= coarse
ifeq ($(SAVABLE),fine)
SAVABLE_SET :=
else
SAVABLE_SET := --set grid.knee_points=5 --set grid.hip_points=9 --set chunk_cells=5
endif
PAPER_MODEL := configs/paper/model.yaml
# What make reproduce compares, and under which names, is the results manifest configs/paper/reproduce.yaml:
# the compared controllers, Sect. 6's future-work variants and Sect. 4.2's ZMP hypotheses (viability
# options, none a default; docs/zmp_hypotheses.md). make reproduce reads its lists (COMPARED, VARIANTS,
# SHIPPED_VARIANTS, ZMP_HYP, ZMP_SETS_NAME) from $(OUT)/manifest.mk, which it writes from the manifest, and
# the report reads the copy the run leaves in $(OUT)/manifest.yaml.
MANIFEST = $(BIN)/python -m orthosis_cli.report.manifest
# Sect. 5 on the virtual rig (report/sect5.py): a start outside the viability grid, 5 s, the rig's actuator
# limits lifted to the experiment's torques (45.6 and 59.4 Nm peaks), at the default and at 2 Nm of added
# Coulomb friction per joint; and a simulated scan of starts outside the grid against Coulomb friction
SECT5_START := [3.74701347,-30.0,80.0]
# start B: knee -5, hip 85 deg (balanced ankle), where the simulated scan finds the MBC alone destabilised
SECT5_START_B := [-9.48801974,-5.0,85.0]
SECT5_RIG := --set experiments.crouch_to_stand.duration_s=5 --set "experiments.crouch_to_stand.initial_deg=$(SECT5_START)" \
  --set safety.torque_fault_nm=100 --set safety.torque_limit_nm=60 --set safety.thermal=false --set truth.motor.stall_torque_nm=120
SECT5_FRICTION := --set truth.extra_friction.knee_coulomb_nm=2.0 --set truth.extra_friction.hip_coulomb_nm=2.0
SECT5_SCAN := 1 2 4
# the discussion's 30 deg hip oscillation: three times the default chatter, the guard off, 2 Nm added friction
SECT5_CHATTER := --set truth.chatter.amplitude_nm=6 --set host.chatter_guard=false $(SECT5_FRICTION)
NOFOOT_STARTS ?= 30
NOFOOT_BUDGET ?= 5000

all: test

$(STAMP): pyproject.toml setup.py orthosis_cli/sim/_kernel.c orthosis_cli/sim/_kernel_lanes.h
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

# pytest-xdist: one worker per core (the suite takes about 14 CPU minutes; 7.5 minutes on 2 cores)
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --durations=25

# The inner loop: every module's tests without the long grids (slow), the adaptive-integration references
# (reference) and the wall-clock rig runs (realtime); make test still runs everything
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m "not slow and not reference and not realtime"

# Many more fuzz examples and kill trials than make test runs: ORTHOSIS_FUZZ times each reader's and writer's
# count (tests/fuzz_support.py); the examples tried and clean per reader go to $(OUT)/fuzz_report.json.
FUZZ ?= 20
fuzz: $(STAMP)
	mkdir -p $(OUT)
	rm -f $(OUT)/fuzz_report.json $(OUT)/fuzz_running_*.txt
	ORTHOSIS_FUZZ=$(FUZZ) ORTHOSIS_FUZZ_REPORT=$(abspath $(OUT))/fuzz_report.json \
	  $(BIN)/python -m pytest -q -n auto -p no:cacheprovider tests/test_fuzz_readers.py tests/test_fuzz_sweep.py \
	  tests/test_kill_during_write.py; rc=$$?; \
	for f in $(OUT)/fuzz_running_*.txt; do [ -e "$$f" ] && { echo "a worker ended while running ($$f):"; cat "$$f"; }; done; \
	cat $(OUT)/fuzz_report.json; exit $$rc

lint: $(STAMP)
	$(BIN)/ruff check orthosis_cli tests benchmarks
	$(BIN)/ruff format --check orthosis_cli tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports
	$(BIN)/pytest -q -p no:cacheprovider tests/test_docstrings.py

format: $(STAMP)
	$(BIN)/ruff format orthosis_cli tests benchmarks
	$(BIN)/ruff check --fix orthosis_cli tests benchmarks

# The README's and docs' result numbers against the results (each marked <!-- result: FILE KEY -->, see
# orthosis_cli/report/docnumbers.py): a stale one fails with its file:line, both values and the key; the
# last step of make reproduce (the stamp $(OUT)/.docs-checked). They quote the coarse run, so DESIGN, ROBUST or SAVABLE=fine skips it.
# python -m orthosis_cli.report.docnumbers $(OUT) --fix writes the results into the documents.
ifeq ($(DESIGN)$(ROBUST)$(SAVABLE),coarsecoarsecoarse)
CHECK_DOCS = $(BIN)/python -m orthosis_cli.report.docnumbers $(OUT) README.md 'docs/*.md'
DOCS_CHECKED := $(OUT)/.docs-checked
else
DOCS_CHECKED :=
CHECK_DOCS = @echo "check-docs: skipped (the docs quote DESIGN=coarse ROBUST=coarse SAVABLE=coarse)"
endif
# The main job: the paper's chain on the shipped defaults, then the steps beyond it (docs/reproduce.md).
# Every result is a file target in $(OUT)/ made from the configs, artefacts and code it depends on (the
# code through the stamp $(OUT)/.code, remade when any file of orthosis_cli/ changes), so a second
# make reproduce does nothing, a touched controller config remakes that controller's results and the
# report, and make -j2 reproduce runs independent steps side by side.  make reproduce-full runs every
# map on the default grids (DESIGN=fine ROBUST=fine SAVABLE=fine); DASK=tcp://HOST:PORT sends the maps,
# designs, robustness runs, savable and the plan library to a Dask scheduler.
reproduce: $(OUT)/REPORT.md $(DOCS_CHECKED)
	@echo "$(OUT)/REPORT.md is up to date"

reproduce-full:
	$(MAKE) reproduce DESIGN=fine ROBUST=fine SAVABLE=fine

# A file that is half-written when its recipe fails (a --json redirect) is deleted, so the next make
# remakes it; no result is an intermediate that make may delete.
.DELETE_ON_ERROR:
.SECONDARY:

DASK ?=
DASK_OPT := $(if $(DASK),--dask $(DASK))
CODE := $(shell find orthosis_cli -name __pycache__ -prune -o -type f \( -name '*.py' -o -name '*.c' -o -name '*.h' \
  -o -name '*.dbc' \) -print) pyproject.toml setup.py
D := $(OUT)/.code
M := $(OUT)/model.h5
VIA := configs/paper/viability.yaml
SIMC := configs/paper/simulate.yaml
ANC := configs/paper/analyze.yaml
ROBC := configs/paper/robustness.yaml
RIGC := configs/rig/rig.yaml configs/rig/truth.yaml
RIG := --truth configs/rig/truth.yaml

ifneq ($(filter reproduce $(OUT)/%,$(MAKECMDGOALS)),)
# the manifest's lists (configs/paper/reproduce.yaml), written once by the venv's Python: make remakes an
# included file first and reads it again
include $(OUT)/manifest.mk
# a setting's stamp is rewritten only when its value changed: DESIGN=fine and back remakes the designs only
# (not by make -n, which changes nothing, and so does not list what a changed setting would remake)
stamp_setting = $(if $(findstring n,$(firstword -$(MAKEFLAGS))),,$(shell mkdir -p $(OUT) && { printf '%s\n' '$(2)' | cmp -s - $(OUT)/.set_$(1) || printf '%s\n' '$(2)' > $(OUT)/.set_$(1); }))
$(call stamp_setting,design,$(DESIGN_SET))
$(call stamp_setting,robust,$(ROBUST_SET))
$(call stamp_setting,savable,$(SAVABLE_SET))
ifneq ($(SHIPPED_VARIANTS),)
$(SHIPPED_VARIANTS:%=$(OUT)/%.yaml): $(OUT)/%.yaml: configs/paper/%.yaml
	cp $< $@
endif
endif

$(OUT)/manifest.mk: configs/paper/reproduce.yaml $(D)
	{ echo "COMPARED := $$($(MANIFEST) compared)"; echo "VARIANTS := $$($(MANIFEST) variants)"; \
	  echo "SHIPPED_VARIANTS := $$($(MANIFEST) shipped-variants)"; echo "ZMP_HYP := $$($(MANIFEST) zmp)"; \
	  for h in $$($(MANIFEST) zmp); do echo "ZMP_SETS_$$h := $$($(MANIFEST) zmp-sets $$h)"; done; } > $@.tmp
	mv $@.tmp $@

$(D): $(CODE) | $(STAMP)
	mkdir -p $(OUT)
	touch $@

$(OUT)/manifest.yaml: configs/paper/reproduce.yaml $(D)
	cp $< $@

# Sect. 2's model, J and the eigenvalues of Table 7 (analyze)
$(M): configs/paper/shank.yaml configs/paper/thigh_torso.yaml configs/paper/ankle.yaml configs/paper/assemble.yaml $(D)
	$(ORTHOSIS) assemble --shank configs/paper/shank.yaml --thigh-torso configs/paper/thigh_torso.yaml \
	  --ankle configs/paper/ankle.yaml --config configs/paper/assemble.yaml --out $@ --overwrite
$(OUT)/analyze_%.json: configs/paper/%.yaml $(ANC) $(M) $(D)
	$(ORTHOSIS) analyze --model $(M) --controller $< --json > $@
$(OUT)/analyze_mbc_table7_mode.json: configs/paper/mbc.yaml $(ANC) $(M) $(D)
	$(ORTHOSIS) analyze --model $(M) --controller $< --set friction_mode=paper --json > $@

# gain synthesis by closed-loop pole placement (Sect. 3.1, 4.1), checked by analyze and simulated
$(OUT)/synth_%.h5 $(OUT)/synth_%.yaml $(OUT)/synth_%.json: configs/paper/synthesize_%.yaml $(M) $(D)
	$(ORTHOSIS) synthesize --model $(M) --type $* --config $< --seed 0 \
	  --out $(OUT)/synth_$*.h5 --overwrite --json > $(OUT)/synth_$*.json
$(OUT)/analyze_synth_%.json: $(OUT)/synth_%.yaml $(ANC) $(M) $(D)
	$(ORTHOSIS) analyze --model $(M) --controller $< --json > $@
$(OUT)/sim_synth_%.h5 $(OUT)/sim_synth_%.json: $(OUT)/synth_%.yaml $(SIMC) $(M) $(D)
	$(ORTHOSIS) simulate --model $(M) --controller $< --config $(SIMC) \
	  --out $(OUT)/sim_synth_$*.h5 --overwrite --json > $(OUT)/sim_synth_$*.json

# crouch-to-stand in simulation (Sect. 4.1, Figs. 9-10) and the ZMP with the mass the paper's claim needs
$(OUT)/sim_mbc.h5 $(OUT)/sim_mbc.json $(OUT)/fig9_mbc.png &: configs/paper/mbc.yaml $(SIMC) $(M) $(D)
	$(ORTHOSIS) simulate --model $(M) --controller $< --config $(SIMC) \
	  --out $(OUT)/sim_mbc.h5 --plot $(OUT)/fig9_mbc.png --compare --overwrite --json > $(OUT)/sim_mbc.json
$(OUT)/sim_lqr.h5 $(OUT)/sim_lqr.json $(OUT)/fig10_lqr.png &: configs/paper/lqr.yaml $(SIMC) $(M) $(D)
	$(ORTHOSIS) simulate --model $(M) --controller $< --config $(SIMC) \
	  --out $(OUT)/sim_lqr.h5 --plot $(OUT)/fig10_lqr.png --overwrite --json > $(OUT)/sim_lqr.json
$(OUT)/sim_mbc_frictionless.h5 $(OUT)/sim_mbc_frictionless.json &: configs/paper/mbc.yaml $(SIMC) $(M) $(D)
	$(ORTHOSIS) simulate --model $(M) --controller $< --config $(SIMC) \
	  --set plant.coulomb=false --set plant.bias=false --set plant.viscous=false --set plant.ankle_damping=false \
	  --out $(OUT)/sim_mbc_frictionless.h5 --overwrite --json > $(OUT)/sim_mbc_frictionless.json
define sim_mass
$(ORTHOSIS) simulate --model $(M) --controller $< --config $(SIMC) --model-set assumptions.supported_mass_kg=$(1) \
  --out $(OUT)/sim_$*_$(1)kg.h5 --overwrite --json > $(OUT)/sim_$*_$(1)kg.json
endef
$(OUT)/sim_%_23kg.h5 $(OUT)/sim_%_23kg.json: configs/paper/%.yaml $(SIMC) $(M) $(D)
	$(call sim_mass,23)
$(OUT)/sim_%_24kg.h5 $(OUT)/sim_%_24kg.json: configs/paper/%.yaml $(SIMC) $(M) $(D)
	$(call sim_mass,24)

# regions of viability (Sect. 4.2, Figs. 11-12)
define viability_fig
$(ORTHOSIS) viability --model $(M) --controller $< --config $(VIA) $(DASK_OPT) \
  --out $(OUT)/viability_$(1).h5 --plot $(OUT)/$(2)_$(1).png --overwrite --json > $(OUT)/viability_$(1).json
endef
$(OUT)/viability_mbc.h5 $(OUT)/viability_mbc.json $(OUT)/fig11_mbc.png &: configs/paper/mbc.yaml $(VIA) $(M) $(D)
	$(call viability_fig,mbc,fig11)
$(OUT)/viability_lqr.h5 $(OUT)/viability_lqr.json $(OUT)/fig12_lqr.png &: configs/paper/lqr.yaml $(VIA) $(M) $(D)
	$(call viability_fig,lqr,fig12)

# the virtual rig (Sect. 5): crouch-to-stand over the python-can virtual bus, lock-step
define rig_fig
$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) \
  --out $(OUT)/rig_$(1).h5 --plot $(OUT)/$(2)_$(1).png --overwrite --json > $(OUT)/rig_$(1).json
endef
$(OUT)/rig_mbc.h5 $(OUT)/rig_mbc.json $(OUT)/fig13_rig_mbc.png &: configs/paper/mbc.yaml $(RIGC) $(M) $(D)
	$(call rig_fig,mbc,fig13_rig)
$(OUT)/rig_lqr.h5 $(OUT)/rig_lqr.json $(OUT)/fig14_rig_lqr.png &: configs/paper/lqr.yaml $(RIGC) $(M) $(D)
	$(call rig_fig,lqr,fig14_rig)

# beyond the paper: gains designed on the nonlinear, torque-limited plant (configs/paper/model.yaml)
DESIGN_TYPE_mbc := mbc
DESIGN_TYPE_lqr := linear
$(OUT)/design_%.h5 $(OUT)/design_%.yaml $(OUT)/design_%.json $(OUT)/pareto_%.png: configs/paper/design_%.yaml \
  $(PAPER_MODEL) $(OUT)/.set_design $(D)
	$(ORTHOSIS) synthesize --model $(PAPER_MODEL) --type $(DESIGN_TYPE_$*) --objective viability --config $< \
	  $(DESIGN_SET) $(DASK_OPT) --out $(OUT)/design_$*.h5 --plot $(OUT)/pareto_$*.png --overwrite \
	  --json > $(OUT)/design_$*.json
$(OUT)/paper_%.yaml: configs/paper/%.yaml
	cp $< $@

# beyond the paper: the ceiling, which starts some torque history within the limit stands up; then plan
# and track: a plan (margins, time-varying LQR) for every savable start, the nearest ones tracked from any
# start (configs/paper/plan.yaml; docs/plan.md), compared with the others below
$(OUT)/savable.h5 $(OUT)/savable.json $(OUT)/savable.png &: configs/paper/savable.yaml $(PAPER_MODEL) \
  $(OUT)/.set_savable $(D)
	$(ORTHOSIS) savable --model $(PAPER_MODEL) --config $< $(SAVABLE_SET) $(DASK_OPT) \
	  --out $(OUT)/savable.h5 --plot $(OUT)/savable.png --overwrite --json > $(OUT)/savable.json
$(OUT)/library.h5 $(OUT)/library.json &: $(OUT)/savable.h5 configs/paper/plan.yaml $(PAPER_MODEL) $(D)
	$(ORTHOSIS) plan --model $(PAPER_MODEL) --library $< --knee-deg -23.6 --hip-deg 54 \
	  --config configs/paper/plan.yaml $(DASK_OPT) --out $(OUT)/library.h5 --overwrite --json > $(OUT)/library.json
$(OUT)/plan_track.yaml: $(OUT)/library.h5
	printf 'kind: orthosis/controller\nschema_version: 1\ntype: library\nlibrary:\n  library: library.h5\n  pick: blend\n' > $@
# plan and track on the virtual rig: Sect. 4.1's crouch, every default non-ideality, 5 s
$(OUT)/rig_plan_track.h5 $(OUT)/rig_plan_track.json &: $(OUT)/plan_track.yaml $(RIGC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) run-rig --model $(PAPER_MODEL) --controller $< -e crouch-to-stand $(RIG) \
	  --set experiments.crouch_to_stand.duration_s=5 --set trace=none \
	  --out $(OUT)/rig_plan_track.h5 --overwrite --json > $(OUT)/rig_plan_track.json

# beyond the paper: nonlinear MPC, one real-time iteration every 10 ms (configs/paper/mpc.yaml; docs/mpc.md):
# the crouch, the default grid and the savable map's grid, each map's cells judged to their first failure
# (the share that stands up is the same, the kinds of failure are the first ones, the map takes a quarter
# of the time), and the rig with every default non-ideality
MPC := configs/paper/mpc.yaml
MPC_STOP := --set judging.stop_at_first_failure=true
$(OUT)/mpc_sim.h5 $(OUT)/mpc_sim.json &: $(MPC) $(SIMC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) simulate --model $(PAPER_MODEL) --controller $(MPC) --config $(SIMC) \
	  --out $(OUT)/mpc_sim.h5 --overwrite --json > $(OUT)/mpc_sim.json
$(OUT)/mpc_grid.h5 $(OUT)/mpc_grid.json $(OUT)/mpc_grid.png &: $(MPC) $(VIA) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(MPC) --config $(VIA) $(MPC_STOP) $(DASK_OPT) \
	  --out $(OUT)/mpc_grid.h5 --plot $(OUT)/mpc_grid.png --overwrite --json > $(OUT)/mpc_grid.json
$(OUT)/sav_mpc.h5 $(OUT)/sav_mpc.json $(OUT)/sav_mpc.png &: $(MPC) $(VIA) $(PAPER_MODEL) $(OUT)/.set_savable $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(MPC) --config $(VIA) $(SAVABLE_SET) $(MPC_STOP) \
	  $(DASK_OPT) --out $(OUT)/sav_mpc.h5 --plot $(OUT)/sav_mpc.png --overwrite --json > $(OUT)/sav_mpc.json
$(OUT)/rig_mpc.h5 $(OUT)/rig_mpc.json &: $(MPC) $(RIGC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) run-rig --model $(PAPER_MODEL) --controller $(MPC) -e crouch-to-stand $(RIG) \
	  --set experiments.crouch_to_stand.duration_s=5 --set trace=none \
	  --out $(OUT)/rig_mpc.h5 --overwrite --json > $(OUT)/rig_mpc.json

$(OUT)/rob_mpc.h5 $(OUT)/rob_mpc.json &: $(MPC) $(ROBC) $(PAPER_MODEL) $(OUT)/.set_robust $(D)
	$(ORTHOSIS) robustness --model $(PAPER_MODEL) --controller $(MPC) --config $(ROBC) $(MPC_ROBUST_SET) $(DASK_OPT) \
	  --out $(OUT)/rob_mpc.h5 --overwrite --json > $(OUT)/rob_mpc.json

# every compared controller (NAME.yaml in $(OUT)) on the shipped model: the default and the held-out grid,
# the crouch, J, robustness and the savable map's grid (its fraction of the possible)
$(OUT)/cmp_%_grid.h5 $(OUT)/cmp_%_grid.json $(OUT)/cmp_%_grid.png: $(OUT)/%.yaml $(VIA) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $< --config $(VIA) $(DASK_OPT) \
	  --out $(OUT)/cmp_$*_grid.h5 --plot $(OUT)/cmp_$*_grid.png --overwrite --json > $(OUT)/cmp_$*_grid.json
$(OUT)/cmp_%_held.h5 $(OUT)/cmp_%_held.json: $(OUT)/%.yaml configs/paper/viability_held_out.yaml $(PAPER_MODEL) $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $< --config configs/paper/viability_held_out.yaml \
	  $(DASK_OPT) --out $(OUT)/cmp_$*_held.h5 --overwrite --json > $(OUT)/cmp_$*_held.json
$(OUT)/cmp_%_sim.h5 $(OUT)/cmp_%_sim.json: $(OUT)/%.yaml $(SIMC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) simulate --model $(PAPER_MODEL) --controller $< --config $(SIMC) \
	  --out $(OUT)/cmp_$*_sim.h5 --overwrite --json > $(OUT)/cmp_$*_sim.json
$(OUT)/cmp_%_analyze.json: $(OUT)/%.yaml $(ANC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller $< --json > $@
$(OUT)/rob_%.h5 $(OUT)/rob_%.json: $(OUT)/%.yaml $(ROBC) $(PAPER_MODEL) $(OUT)/.set_robust $(D)
	$(ORTHOSIS) robustness --model $(PAPER_MODEL) --controller $< --config $(ROBC) --map $(ROBUST_SET) $(DASK_OPT) \
	  --out $(OUT)/rob_$*.h5 --overwrite --json > $(OUT)/rob_$*.json
$(OUT)/sav_cmp_%.h5 $(OUT)/sav_cmp_%.json $(OUT)/sav_cmp_%.png: $(OUT)/%.yaml $(VIA) $(PAPER_MODEL) \
  $(OUT)/.set_savable $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $< --config $(VIA) $(SAVABLE_SET) $(DASK_OPT) \
	  --out $(OUT)/sav_cmp_$*.h5 --plot $(OUT)/sav_cmp_$*.png --overwrite --json > $(OUT)/sav_cmp_$*.json

# beyond the paper: the future-work controllers of Sect. 6 (integral action, the third condition), with
# and without the foot spring (nofoot: --set plant.ankle_stiffness=false)
$(OUT)/var_foot_%_sim.h5 $(OUT)/var_foot_%_sim.json: $(OUT)/%.yaml $(SIMC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) simulate --model $(PAPER_MODEL) --controller $< --config $(SIMC) \
	  --out $(OUT)/var_foot_$*_sim.h5 --overwrite --json > $(OUT)/var_foot_$*_sim.json
$(OUT)/var_nofoot_%_sim.h5 $(OUT)/var_nofoot_%_sim.json: $(OUT)/%.yaml $(SIMC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) simulate --model $(PAPER_MODEL) --controller $< --config $(SIMC) --set plant.ankle_stiffness=false \
	  --out $(OUT)/var_nofoot_$*_sim.h5 --overwrite --json > $(OUT)/var_nofoot_$*_sim.json
$(OUT)/var_foot_%_grid.h5 $(OUT)/var_foot_%_grid.json: $(OUT)/%.yaml $(VIA) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $< --config $(VIA) $(DASK_OPT) \
	  --out $(OUT)/var_foot_$*_grid.h5 --overwrite --json > $(OUT)/var_foot_$*_grid.json
$(OUT)/var_nofoot_%_grid.h5 $(OUT)/var_nofoot_%_grid.json: $(OUT)/%.yaml $(VIA) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $< --config $(VIA) --set plant.ankle_stiffness=false \
	  $(DASK_OPT) --out $(OUT)/var_nofoot_$*_grid.h5 --overwrite --json > $(OUT)/var_nofoot_$*_grid.json
$(OUT)/var_foot_%_rob.h5 $(OUT)/var_foot_%_rob.json: $(OUT)/%.yaml $(ROBC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) robustness --model $(PAPER_MODEL) --controller $< --config $(ROBC) $(DASK_OPT) \
	  --out $(OUT)/var_foot_$*_rob.h5 --overwrite --json > $(OUT)/var_foot_$*_rob.json
$(OUT)/var_foot_%_analyze.json: $(OUT)/%.yaml $(ANC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller $< --json > $@
$(OUT)/var_nofoot_%_analyze.json: $(OUT)/%.yaml $(ANC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller $< --set ankle_stiffness=false --json > $@
# the integral MBC on the virtual rig, 5 s (Sect. 5 saw the paper's MBC 5.8 deg off at the hip at rest)
$(OUT)/var_rig_%.h5 $(OUT)/var_rig_%.json: $(OUT)/%.yaml $(RIGC) $(M) $(D)
	$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) \
	  --set experiments.crouch_to_stand.duration_s=5 --out $(OUT)/var_rig_$*.h5 --overwrite --json > $(OUT)/var_rig_$*.json
# pole placement without the foot spring: a start must be stable within Eq. 19's gain limits; the
# synthesis exits 6 when no sample is (its message and exit code are kept for the report)
$(OUT)/nofoot_synth_%.json $(OUT)/nofoot_synth_%.err $(OUT)/nofoot_synth_%.rc: configs/paper/synthesize_%.yaml \
  $(PAPER_MODEL) $(D)
	$(ORTHOSIS) synthesize --model $(PAPER_MODEL) --type $* --config $< --seed 0 \
	  --set ankle_stiffness=false --set screen.plant.ankle_stiffness=false --set starts=$(NOFOOT_STARTS) \
	  --set selection=lowest-J-stable-feasible --set sampling_budget=$(NOFOOT_BUDGET) \
	  --out $(OUT)/nofoot_synth_$*.h5 --overwrite --json > $(OUT)/nofoot_synth_$*.json 2> $(OUT)/nofoot_synth_$*.err; \
	echo $$? > $(OUT)/nofoot_synth_$*.rc

# Appendix 2's MBC gains recovered inside Eq. 22's rounding, Eq. 25 tested for LQR weights, and the
# recovered gains run beside Eq. 22's
$(OUT)/mbc_appendix2.yaml $(OUT)/recover_mbc.json &: configs/paper/recover_mbc.yaml $(PAPER_MODEL) $(D)
	$(ORTHOSIS) recover-gains --model $(PAPER_MODEL) --config $< \
	  --out $(OUT)/mbc_appendix2.yaml --overwrite --json > $(OUT)/recover_mbc.json
$(OUT)/analyze_mbc_appendix2.json: configs/paper/mbc_appendix2.yaml $(ANC) $(PAPER_MODEL) $(D)
	$(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller $< --set friction_mode=paper --json > $@
$(OUT)/sim_mbc_appendix2.h5 $(OUT)/sim_mbc_appendix2.json &: configs/paper/mbc_appendix2.yaml $(SIMC) $(M) $(D)
	$(ORTHOSIS) simulate --model $(M) --controller $< --config $(SIMC) \
	  --out $(OUT)/sim_mbc_appendix2.h5 --overwrite --json > $(OUT)/sim_mbc_appendix2.json
$(OUT)/viability_mbc_appendix2.h5 $(OUT)/viability_mbc_appendix2.json &: configs/paper/mbc_appendix2.yaml $(VIA) $(M) $(D)
	$(ORTHOSIS) viability --model $(M) --controller $< --config $(VIA) $(DASK_OPT) \
	  --out $(OUT)/viability_mbc_appendix2.h5 --overwrite --json > $(OUT)/viability_mbc_appendix2.json

# the ZMP claim of Sect. 4.2: each hypothesis's maps for both paper controllers (the hypothesis's --set
# options are the manifest's, ZMP_SETS_NAME in manifest.mk)
define zmp_map
$(ORTHOSIS) viability --model $(M) --controller $< --config $(VIA) $(ZMP_SETS_$*) $(DASK_OPT) \
  --out $(OUT)/zmp_$*_$(1).h5 --overwrite --json > $(OUT)/zmp_$*_$(1).json
endef
$(OUT)/zmp_%_mbc.h5 $(OUT)/zmp_%_mbc.json: configs/paper/mbc.yaml $(VIA) $(M) $(OUT)/manifest.mk $(D)
	$(call zmp_map,mbc)
$(OUT)/zmp_%_lqr.h5 $(OUT)/zmp_%_lqr.json: configs/paper/lqr.yaml $(VIA) $(M) $(OUT)/manifest.mk $(D)
	$(call zmp_map,lqr)

# Sect. 5: the rig from outside the grid (default and added friction, and start B), the scan of Coulomb
# friction, the discussion's hip oscillation, and 30 s of the MBC from Sect. 4.1's crouch with every
# non-ideality on, legs coupled (the default) and independent. A device fault in these runs is a result
# (exit 8: the artefact holds the run up to the fault, and the report says so); any other exit stops make.
FAULT_IS_A_RESULT = rc=$$?; [ $$rc -eq 0 ] || [ $$rc -eq 8 ]
$(OUT)/rig_sect5_%.h5 $(OUT)/rig_sect5_%.json: configs/paper/%.yaml $(RIGC) $(M) $(D)
	$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) $(SECT5_RIG) --set trace=none \
	  --out $(OUT)/rig_sect5_$*.h5 --overwrite --json > $(OUT)/rig_sect5_$*.json; $(FAULT_IS_A_RESULT)
$(OUT)/rig_sect5_%_friction.h5 $(OUT)/rig_sect5_%_friction.json: configs/paper/%.yaml $(RIGC) $(M) $(D)
	$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) $(SECT5_RIG) $(SECT5_FRICTION) \
	  --set trace=none --out $(OUT)/rig_sect5_$*_friction.h5 --overwrite --json > $(OUT)/rig_sect5_$*_friction.json; \
	$(FAULT_IS_A_RESULT)
$(OUT)/rig_sect5_%_b.h5 $(OUT)/rig_sect5_%_b.json: configs/paper/%.yaml $(RIGC) $(M) $(D)
	$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) $(SECT5_RIG) \
	  --set "experiments.crouch_to_stand.initial_deg=$(SECT5_START_B)" --set trace=none \
	  --out $(OUT)/rig_sect5_$*_b.h5 --overwrite --json > $(OUT)/rig_sect5_$*_b.json; $(FAULT_IS_A_RESULT)
define sect5_scan
$(ORTHOSIS) viability --model $(M) --controller $< --config $(VIA) \
  --set 'grid.knee_deg=[-60.0,0.0]' --set 'grid.hip_deg=[60.0,100.0]' --set grid.hip_points=9 $(DASK_OPT) \
  --model-set friction.knee_coulomb_nm=$$(python3 -c "print(0.6882*$*)") \
  --model-set friction.hip_coulomb_nm=$$(python3 -c "print(0.6038*$*)") \
  --out $(OUT)/sect5_scan_$(1)_x$*.h5 --overwrite --json > $(OUT)/sect5_scan_$(1)_x$*.json
endef
$(OUT)/sect5_scan_mbc_x%.h5 $(OUT)/sect5_scan_mbc_x%.json: configs/paper/mbc.yaml $(VIA) $(M) $(D)
	$(call sect5_scan,mbc)
$(OUT)/sect5_scan_lqr_x%.h5 $(OUT)/sect5_scan_lqr_x%.json: configs/paper/lqr.yaml $(VIA) $(M) $(D)
	$(call sect5_scan,lqr)
$(OUT)/rig_osc_mbc.h5 $(OUT)/rig_osc_mbc.json &: configs/paper/mbc.yaml $(RIGC) $(M) $(D)
	$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) \
	  --set experiments.crouch_to_stand.duration_s=10 $(SECT5_CHATTER) \
	  --set trace=none --out $(OUT)/rig_osc_mbc.h5 --overwrite --json > $(OUT)/rig_osc_mbc.json
# a fault here is a result (its exit code is kept for the report)
$(OUT)/rig_long_mbc_%.json $(OUT)/rig_long_mbc_%.rc: configs/paper/mbc.yaml $(RIGC) $(M) $(D)
	$(ORTHOSIS) run-rig --model $(M) --controller $< -e crouch-to-stand $(RIG) \
	  --set experiments.crouch_to_stand.duration_s=30 --set truth.legs.coupling=$* \
	  --set trace=none --out $(OUT)/rig_long_mbc_$*.h5 --overwrite --json > $(OUT)/rig_long_mbc_$*.json; \
	echo $$? > $(OUT)/rig_long_mbc_$*.rc

# identification from the shipped datasets (Sect. 2.3-2.6), then Eq. 11 again
$(OUT)/ankle.h5 $(OUT)/fig4_ankle.png &: datasets/ankle_load.h5 configs/identify/ankle.yaml $(D)
	$(ORTHOSIS) identify-ankle --data $< --config configs/identify/ankle.yaml \
	  --out $(OUT)/ankle.h5 --plot $(OUT)/fig4_ankle.png --overwrite
$(OUT)/shank.h5 $(OUT)/fig5_shank.png &: datasets/shank_release.h5 $(OUT)/ankle.h5 configs/identify/shank.yaml $(D)
	$(ORTHOSIS) identify-shank --data $< --ankle $(OUT)/ankle.h5 --config configs/identify/shank.yaml \
	  --out $(OUT)/shank.h5 --plot $(OUT)/fig5_shank.png --overwrite
$(OUT)/thigh_torso.h5 $(OUT)/fig7_thigh_torso.png &: datasets/thigh_torso_excitation.h5 configs/identify/thigh_torso.yaml $(D)
	$(ORTHOSIS) identify-thigh-torso --data $< --config configs/identify/thigh_torso.yaml \
	  --out $(OUT)/thigh_torso.h5 --plot $(OUT)/fig7_thigh_torso.png --overwrite
$(OUT)/model_identified.h5: $(OUT)/shank.h5 $(OUT)/thigh_torso.h5 $(OUT)/ankle.h5 configs/paper/assemble.yaml $(D)
	$(ORTHOSIS) assemble --shank $(OUT)/shank.h5 --thigh-torso $(OUT)/thigh_torso.h5 --ankle $(OUT)/ankle.h5 \
	  --config configs/paper/assemble.yaml --out $@ --overwrite

# what the report reads: every result above (the lists are the manifest's)
RESULTS = $(addprefix $(OUT)/,manifest.yaml model.h5 analyze_mbc.json analyze_lqr.json analyze_mbc_table7_mode.json \
  $(foreach t,mbc lqr,synth_$(t).json analyze_synth_$(t).json sim_synth_$(t).json) \
  sim_mbc.json sim_lqr.json sim_mbc_frictionless.json $(foreach c,mbc lqr,$(foreach m,23 24,sim_$(c)_$(m)kg.json)) \
  viability_mbc.json viability_lqr.json rig_mbc.json rig_lqr.json design_mbc.json design_lqr.json \
  savable.json library.json rig_plan_track.json mpc_sim.json mpc_grid.json sav_mpc.json rig_mpc.json rob_mpc.json \
  $(foreach c,$(COMPARED),cmp_$(c)_grid.json cmp_$(c)_held.json cmp_$(c)_sim.json cmp_$(c)_analyze.json \
    rob_$(c).json sav_cmp_$(c).json) \
  $(foreach c,$(VARIANTS),$(foreach p,foot nofoot,var_$(p)_$(c)_sim.json var_$(p)_$(c)_grid.json \
    var_$(p)_$(c)_analyze.json) var_foot_$(c)_rob.json) \
  var_rig_paper_mbc.json var_rig_mbc_integral.json $(foreach t,mbc lqr,nofoot_synth_$(t).rc) \
  recover_mbc.json analyze_mbc_appendix2.json sim_mbc_appendix2.json viability_mbc_appendix2.json \
  $(foreach h,$(ZMP_HYP),zmp_$(h)_mbc.json zmp_$(h)_lqr.json) \
  $(foreach c,mbc lqr,rig_sect5_$(c).json rig_sect5_$(c)_friction.json rig_sect5_$(c)_b.json \
    $(foreach f,$(SECT5_SCAN),sect5_scan_$(c)_x$(f).json)) \
  rig_osc_mbc.json rig_long_mbc_rigid.rc rig_long_mbc_independent.rc \
  ankle.h5 shank.h5 thigh_torso.h5 model_identified.h5)
$(OUT)/REPORT.md: $(RESULTS) $(D)
	$(ORTHOSIS) report $(OUT) --out $@ --overwrite
	@echo "wrote $@"

$(OUT)/.docs-checked: $(OUT)/REPORT.md README.md $(wildcard docs/*.md)
	$(CHECK_DOCS)
	touch $@

check-docs: $(STAMP)
	$(CHECK_DOCS)

# Regenerate the shipped identification datasets (synthetic: recorded on the virtual rig, seed 6;
# chatter and extra friction off, accelerometer calibrated; see datasets/README.md).
datasets: $(STAMP)
	for e in ankle-load shank-release thigh-torso-excitation; do \
	  $(ORTHOSIS) run-rig --model configs/paper/model.yaml --config configs/rig/rig.yaml --truth configs/rig/truth.yaml \
	    -e $$e --seed 6 --set truth.chatter.enabled=false --set truth.extra_friction.enabled=false \
	    --set 'truth.sensors.accel_bias_m_per_s2=[0.0,0.0]' --set trace=none \
	    --out datasets/$$(echo $$e | tr - _).h5 --overwrite || exit 1; \
	done

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

# The rig soak (issue 14, docs/rig.md): 60 s of crouch-to-stand with every non-ideality and the fault
# schedule of configs/rig/soak.yaml; prints wall time, faults injected and survived, final state, log
# end and peak RSS (about 50 s on 2 cores). Not part of make test or make reproduce.
soak: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/python benchmarks/soak.py --out $(OUT)

# The plan library of the default grid, judged on a sample of the held-out grid (issue 29, docs/plan.md): the
# savable map of configs/paper/savable.yaml (13 x 33), a plan for each savable start, and on every second knee
# and every eighth hip point of the held-out grid (12 x 8, no plan's start) the savable map and the library's
# viability map; prints the fraction of the possible.  About 1 h 40 min on 2 cores (the map 47 min, the library
# 36 min, the sample 17 min, measured apart).  Not part of make reproduce.
HELD_SAMPLE := --set 'grid.knee_deg=[-29.375,-1.875]' --set 'grid.hip_deg=[-19.375,50.625]' \
  --set grid.knee_points=12 --set grid.hip_points=8
plan-held-out: $(STAMP)
	mkdir -p $(OUT)/held_out
	$(ORTHOSIS) savable --model $(PAPER_MODEL) --config configs/paper/savable.yaml \
	  --out $(OUT)/held_out/savable_default.h5 --overwrite --json > $(OUT)/held_out/savable_default.json
	$(ORTHOSIS) plan --model $(PAPER_MODEL) --library $(OUT)/held_out/savable_default.h5 --knee-deg -23.6 --hip-deg 54 \
	  --config configs/paper/plan.yaml --out $(OUT)/held_out/library.h5 --overwrite --json > $(OUT)/held_out/library.json
	$(ORTHOSIS) savable --model $(PAPER_MODEL) --config configs/paper/savable.yaml $(HELD_SAMPLE) \
	  --out $(OUT)/held_out/savable_sample.h5 --overwrite --json > $(OUT)/held_out/savable_sample.json
	$(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(OUT)/held_out/library.h5 \
	  --config configs/paper/viability_held_out.yaml $(HELD_SAMPLE) \
	  --out $(OUT)/held_out/library_sample.h5 --overwrite --json > $(OUT)/held_out/library_sample.json
	$(BIN)/python -c "import json, sys; from pathlib import Path; from orthosis_cli.report.common import possible; \
	  d = Path(sys.argv[1]); json.dump(possible(d / 'library_sample.h5', d / 'savable_sample.h5'), sys.stdout, indent=1)" \
	  $(OUT)/held_out | tee $(OUT)/held_out/possible.json

clean:
	rm -rf $(OUT) .pytest_cache .mypy_cache .ruff_cache
