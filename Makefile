# orthosis-cli: reproduce the paper and test the tool.
# Everything runs in a local virtual environment (.venv) that the targets create.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= results
ORTHOSIS := $(BIN)/orthosis

.PHONY: all test test-fast lint format reproduce check-docs bench datasets clean venv fuzz soak plan-held-out

# The designs on the nonlinear plant (synthesize --objective viability): coarse (a 7 x 17 design grid,
# shorter searches) keeps make reproduce within a few minutes; DESIGN=fine designs on the default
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
ifeq ($(ROBUST),fine)
ROBUST_SET :=
else
ROBUST_SET := --set map.grid.knee_points=7 --set map.grid.hip_points=17 --set map.draws=50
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
# options, none a default; docs/zmp_hypotheses.md). The lists are read from it when a recipe runs (after the
# venv exists), and the report reads the copy the run leaves in $(OUT)/manifest.yaml.
MANIFEST = $(BIN)/python -m orthosis_cli.report.manifest
COMPARED = $(shell $(MANIFEST) compared)
VARIANTS = $(shell $(MANIFEST) variants)
SHIPPED_VARIANTS = $(shell $(MANIFEST) shipped-variants)
ZMP_HYP = $(shell $(MANIFEST) zmp)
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

# The main job: the paper's chain on the shipped defaults.  Outputs go to $(OUT)/.
reproduce: $(STAMP)
	mkdir -p $(OUT)
	cp configs/paper/reproduce.yaml $(OUT)/manifest.yaml
	$(ORTHOSIS) assemble --shank configs/paper/shank.yaml --thigh-torso configs/paper/thigh_torso.yaml \
	  --ankle configs/paper/ankle.yaml --config configs/paper/assemble.yaml --out $(OUT)/model.h5 --overwrite
	$(ORTHOSIS) analyze --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml --json > $(OUT)/analyze_mbc.json
	$(ORTHOSIS) analyze --model $(OUT)/model.h5 --controller configs/paper/lqr.yaml --json > $(OUT)/analyze_lqr.json
	$(ORTHOSIS) analyze --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml --set friction_mode=paper --json \
	  > $(OUT)/analyze_mbc_table7_mode.json
	# gain synthesis by closed-loop pole placement (Sect. 3.1, 4.1), checked by analyze
	$(ORTHOSIS) synthesize --model $(OUT)/model.h5 --type mbc --config configs/paper/synthesize_mbc.yaml --seed 0 \
	  --out $(OUT)/synth_mbc.h5 --overwrite --json > $(OUT)/synth_mbc.json
	$(ORTHOSIS) analyze --model $(OUT)/model.h5 --controller $(OUT)/synth_mbc.yaml --json > $(OUT)/analyze_synth_mbc.json
	$(ORTHOSIS) synthesize --model $(OUT)/model.h5 --type lqr --config configs/paper/synthesize_lqr.yaml --seed 0 \
	  --out $(OUT)/synth_lqr.h5 --overwrite --json > $(OUT)/synth_lqr.json
	$(ORTHOSIS) analyze --model $(OUT)/model.h5 --controller $(OUT)/synth_lqr.yaml --json > $(OUT)/analyze_synth_lqr.json
	$(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller $(OUT)/synth_mbc.yaml --config configs/paper/simulate.yaml \
	  --out $(OUT)/sim_synth_mbc.h5 --overwrite --json > $(OUT)/sim_synth_mbc.json
	$(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller $(OUT)/synth_lqr.yaml --config configs/paper/simulate.yaml \
	  --out $(OUT)/sim_synth_lqr.h5 --overwrite --json > $(OUT)/sim_synth_lqr.json
	# crouch-to-stand in simulation (Sect. 4.1, Figs. 9-10) and the ZMP with the mass the paper's claim needs
	$(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml --config configs/paper/simulate.yaml \
	  --out $(OUT)/sim_mbc.h5 --plot $(OUT)/fig9_mbc.png --compare --overwrite --json > $(OUT)/sim_mbc.json
	$(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller configs/paper/lqr.yaml --config configs/paper/simulate.yaml \
	  --out $(OUT)/sim_lqr.h5 --plot $(OUT)/fig10_lqr.png --overwrite --json > $(OUT)/sim_lqr.json
	$(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml --config configs/paper/simulate.yaml \
	  --set plant.coulomb=false --set plant.bias=false --set plant.viscous=false --set plant.ankle_damping=false \
	  --out $(OUT)/sim_mbc_frictionless.h5 --overwrite --json > $(OUT)/sim_mbc_frictionless.json
	for m in 23 24; do for c in mbc lqr; do \
	  $(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller configs/paper/$$c.yaml --config configs/paper/simulate.yaml \
	    --model-set assumptions.supported_mass_kg=$$m --out $(OUT)/sim_$${c}_$${m}kg.h5 --overwrite --json \
	    > $(OUT)/sim_$${c}_$${m}kg.json || exit 1; done; done
	# regions of viability (Sect. 4.2, Figs. 11-12)
	$(ORTHOSIS) viability --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml --config configs/paper/viability.yaml \
	  --out $(OUT)/viability_mbc.h5 --plot $(OUT)/fig11_mbc.png --overwrite --json > $(OUT)/viability_mbc.json
	$(ORTHOSIS) viability --model $(OUT)/model.h5 --controller configs/paper/lqr.yaml --config configs/paper/viability.yaml \
	  --out $(OUT)/viability_lqr.h5 --plot $(OUT)/fig12_lqr.png --overwrite --json > $(OUT)/viability_lqr.json
	# the virtual rig (Sect. 5): crouch-to-stand over the python-can virtual bus, lock-step
	$(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml -e crouch-to-stand \
	  --truth configs/rig/truth.yaml --out $(OUT)/rig_mbc.h5 --plot $(OUT)/fig13_rig_mbc.png --overwrite --json > $(OUT)/rig_mbc.json
	$(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/lqr.yaml -e crouch-to-stand \
	  --truth configs/rig/truth.yaml --out $(OUT)/rig_lqr.h5 --plot $(OUT)/fig14_rig_lqr.png --overwrite --json > $(OUT)/rig_lqr.json
	# beyond the paper: gains designed on the nonlinear, torque-limited plant (configs/paper/model.yaml)
	$(ORTHOSIS) synthesize --model $(PAPER_MODEL) --type mbc --objective viability --config configs/paper/design_mbc.yaml \
	  $(DESIGN_SET) --out $(OUT)/design_mbc.h5 --plot $(OUT)/pareto_mbc.png --overwrite --json > $(OUT)/design_mbc.json
	$(ORTHOSIS) synthesize --model $(PAPER_MODEL) --type linear --objective viability --config configs/paper/design_lqr.yaml \
	  $(DESIGN_SET) --out $(OUT)/design_lqr.h5 --plot $(OUT)/pareto_lqr.png --overwrite --json > $(OUT)/design_lqr.json
	cp configs/paper/mbc.yaml $(OUT)/paper_mbc.yaml; cp configs/paper/lqr.yaml $(OUT)/paper_lqr.yaml
	# beyond the paper: the ceiling, which starts some torque history within the limit stands up; then plan
	# and track: a plan (margins, time-varying LQR) for every savable start, the nearest one tracked from any
	# start (configs/paper/plan.yaml; docs/plan.md), compared with the others below
	$(ORTHOSIS) savable --model $(PAPER_MODEL) --config configs/paper/savable.yaml $(SAVABLE_SET) \
	  --out $(OUT)/savable.h5 --plot $(OUT)/savable.png --overwrite --json > $(OUT)/savable.json
	$(ORTHOSIS) plan --model $(PAPER_MODEL) --library $(OUT)/savable.h5 --knee-deg -23.6 --hip-deg 54 \
	  --config configs/paper/plan.yaml \
	  --out $(OUT)/library.h5 --overwrite --json > $(OUT)/library.json
	printf 'kind: orthosis/controller\nschema_version: 1\ntype: library\nlibrary:\n  library: library.h5\n  pick: blend\n' \
	  > $(OUT)/plan_track.yaml
	# plan and track on the virtual rig: Sect. 4.1's crouch, every default non-ideality, 5 s
	$(ORTHOSIS) run-rig --model $(PAPER_MODEL) --controller $(OUT)/plan_track.yaml -e crouch-to-stand \
	  --truth configs/rig/truth.yaml --set experiments.crouch_to_stand.duration_s=5 --set trace=none \
	  --out $(OUT)/rig_plan_track.h5 --overwrite --json > $(OUT)/rig_plan_track.json
	# every compared controller on the shipped model: the default and the held-out grid, the crouch, J, robustness
	for c in $(COMPARED); do \
	  $(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/viability.yaml \
	    --out $(OUT)/cmp_$${c}_grid.h5 --plot $(OUT)/cmp_$${c}_grid.png --overwrite --json > $(OUT)/cmp_$${c}_grid.json && \
	  $(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/viability_held_out.yaml \
	    --out $(OUT)/cmp_$${c}_held.h5 --overwrite --json > $(OUT)/cmp_$${c}_held.json && \
	  $(ORTHOSIS) simulate --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/simulate.yaml \
	    --out $(OUT)/cmp_$${c}_sim.h5 --overwrite --json > $(OUT)/cmp_$${c}_sim.json && \
	  $(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --json > $(OUT)/cmp_$${c}_analyze.json && \
	  $(ORTHOSIS) robustness --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/robustness.yaml \
	    --map $(ROBUST_SET) --out $(OUT)/rob_$$c.h5 --overwrite --json > $(OUT)/rob_$$c.json || exit 1; \
	done
	# beyond the paper: the future-work controllers of Sect. 6 (integral action, the third condition), with
	# and without the foot spring, and pole placement on the pendulum without it
	for c in $(SHIPPED_VARIANTS); do cp configs/paper/$$c.yaml $(OUT)/$$c.yaml; done
	for c in $(VARIANTS); do \
	  for p in foot nofoot; do \
	    if [ $$p = foot ]; then s=""; else s="--set plant.ankle_stiffness=false"; fi; \
	    $(ORTHOSIS) simulate --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/simulate.yaml $$s \
	      --out $(OUT)/var_$${p}_$${c}_sim.h5 --overwrite --json > $(OUT)/var_$${p}_$${c}_sim.json && \
	    $(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/viability.yaml $$s \
	      --out $(OUT)/var_$${p}_$${c}_grid.h5 --overwrite --json > $(OUT)/var_$${p}_$${c}_grid.json && \
	    if [ $$p = foot ]; then \
	      $(ORTHOSIS) robustness --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/robustness.yaml \
	        --out $(OUT)/var_$${p}_$${c}_rob.h5 --overwrite --json > $(OUT)/var_$${p}_$${c}_rob.json; fi && \
	    $(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml \
	      $$(if [ $$p = nofoot ]; then echo --set ankle_stiffness=false; fi) --json > $(OUT)/var_$${p}_$${c}_analyze.json || exit 1; \
	  done; \
	done
	# the integral MBC on the virtual rig, 5 s (Sect. 5 saw the paper's MBC 5.8 deg off at the hip at rest)
	for c in paper_mbc mbc_integral; do \
	  $(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller $(OUT)/$$c.yaml -e crouch-to-stand --truth configs/rig/truth.yaml \
	    --set experiments.crouch_to_stand.duration_s=5 --out $(OUT)/var_rig_$$c.h5 --overwrite --json > $(OUT)/var_rig_$$c.json || exit 1; \
	done
	# pole placement without the foot spring: a start must be stable within Eq. 19's gain limits; the
	# synthesis exits 6 when no sample is (its message and exit code are kept for the report)
	for t in mbc lqr; do \
	  $(ORTHOSIS) synthesize --model $(PAPER_MODEL) --type $$t --config configs/paper/synthesize_$$t.yaml --seed 0 \
	    --set ankle_stiffness=false --set screen.plant.ankle_stiffness=false --set starts=$(NOFOOT_STARTS) \
	    --set selection=lowest-J-stable-feasible --set sampling_budget=$(NOFOOT_BUDGET) \
	    --out $(OUT)/nofoot_synth_$$t.h5 --overwrite --json > $(OUT)/nofoot_synth_$$t.json 2> $(OUT)/nofoot_synth_$$t.err; \
	  echo $$? > $(OUT)/nofoot_synth_$$t.rc; \
	done
	# every compared controller's viability map on the savable map's grid (its fraction of the possible)
	for c in $(COMPARED); do \
	  $(ORTHOSIS) viability --model $(PAPER_MODEL) --controller $(OUT)/$$c.yaml --config configs/paper/viability.yaml \
	    $(SAVABLE_SET) --out $(OUT)/sav_cmp_$$c.h5 --plot $(OUT)/sav_cmp_$$c.png --overwrite --json > $(OUT)/sav_cmp_$$c.json || exit 1; \
	done
	# Appendix 2's MBC gains recovered inside Eq. 22's rounding, Eq. 25 tested for LQR weights, and the
	# recovered gains run beside Eq. 22's (about 13 s; all the steps of issue 15 together: 99-108 s in two measured runs on 2 shared cores)
	$(ORTHOSIS) recover-gains --model $(PAPER_MODEL) --config configs/paper/recover_mbc.yaml \
	  --out $(OUT)/mbc_appendix2.yaml --overwrite --json > $(OUT)/recover_mbc.json
	$(ORTHOSIS) analyze --model $(PAPER_MODEL) --controller configs/paper/mbc_appendix2.yaml --set friction_mode=paper \
	  --json > $(OUT)/analyze_mbc_appendix2.json
	$(ORTHOSIS) simulate --model $(OUT)/model.h5 --controller configs/paper/mbc_appendix2.yaml --config configs/paper/simulate.yaml \
	  --out $(OUT)/sim_mbc_appendix2.h5 --overwrite --json > $(OUT)/sim_mbc_appendix2.json
	$(ORTHOSIS) viability --model $(OUT)/model.h5 --controller configs/paper/mbc_appendix2.yaml --config configs/paper/viability.yaml \
	  --out $(OUT)/viability_mbc_appendix2.h5 --overwrite --json > $(OUT)/viability_mbc_appendix2.json
	# the ZMP claim of Sect. 4.2: each hypothesis's maps for both paper controllers (18 maps, about 25 s)
	$(foreach h,$(ZMP_HYP),$(foreach c,mbc lqr,$(ORTHOSIS) viability --model $(OUT)/model.h5 \
	  --controller configs/paper/$(c).yaml --config configs/paper/viability.yaml $(shell $(MANIFEST) zmp-sets $(h)) \
	  --out $(OUT)/zmp_$(h)_$(c).h5 --overwrite --json > $(OUT)/zmp_$(h)_$(c).json &&)) true
	# Sect. 5: the rig from outside the grid (default and added friction), the scan, and 30 s of the MBC from
	# Sect. 4.1's crouch with every non-ideality on, legs coupled (the default) and independent (about 75 s)
	for c in mbc lqr; do \
	  $(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/$$c.yaml -e crouch-to-stand \
	    --truth configs/rig/truth.yaml $(SECT5_RIG) --set trace=none --out $(OUT)/rig_sect5_$$c.h5 --overwrite \
	    --json > $(OUT)/rig_sect5_$$c.json; \
	  $(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/$$c.yaml -e crouch-to-stand \
	    --truth configs/rig/truth.yaml $(SECT5_RIG) $(SECT5_FRICTION) --set trace=none \
	    --out $(OUT)/rig_sect5_$${c}_friction.h5 --overwrite --json > $(OUT)/rig_sect5_$${c}_friction.json; \
	  $(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/$$c.yaml -e crouch-to-stand \
	    --truth configs/rig/truth.yaml $(SECT5_RIG) --set "experiments.crouch_to_stand.initial_deg=$(SECT5_START_B)" \
	    --set trace=none --out $(OUT)/rig_sect5_$${c}_b.h5 --overwrite --json > $(OUT)/rig_sect5_$${c}_b.json; \
	  for f in $(SECT5_SCAN); do \
	    $(ORTHOSIS) viability --model $(OUT)/model.h5 --controller configs/paper/$$c.yaml --config configs/paper/viability.yaml \
	      --set 'grid.knee_deg=[-60.0,0.0]' --set 'grid.hip_deg=[60.0,100.0]' --set grid.hip_points=9 \
	      --model-set friction.knee_coulomb_nm=$$(python3 -c "print(0.6882*$$f)") \
	      --model-set friction.hip_coulomb_nm=$$(python3 -c "print(0.6038*$$f)") \
	      --out $(OUT)/sect5_scan_$${c}_x$$f.h5 --overwrite --json > $(OUT)/sect5_scan_$${c}_x$$f.json || exit 1; \
	  done; \
	done
	$(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml -e crouch-to-stand \
	  --truth configs/rig/truth.yaml --set experiments.crouch_to_stand.duration_s=10 $(SECT5_CHATTER) \
	  --set trace=none --out $(OUT)/rig_osc_mbc.h5 --overwrite --json > $(OUT)/rig_osc_mbc.json
	for k in rigid independent; do \
	  $(ORTHOSIS) run-rig --model $(OUT)/model.h5 --controller configs/paper/mbc.yaml -e crouch-to-stand \
	    --truth configs/rig/truth.yaml --set experiments.crouch_to_stand.duration_s=30 --set truth.legs.coupling=$$k \
	    --set trace=none --out $(OUT)/rig_long_mbc_$$k.h5 --overwrite --json > $(OUT)/rig_long_mbc_$$k.json; \
	  echo $$? > $(OUT)/rig_long_mbc_$$k.rc; \
	done
	# identification from the shipped datasets (Sect. 2.3-2.6), then Eq. 11 again
	$(ORTHOSIS) identify-ankle --data datasets/ankle_load.h5 --config configs/identify/ankle.yaml \
	  --out $(OUT)/ankle.h5 --plot $(OUT)/fig4_ankle.png --overwrite
	$(ORTHOSIS) identify-shank --data datasets/shank_release.h5 --ankle $(OUT)/ankle.h5 \
	  --config configs/identify/shank.yaml --out $(OUT)/shank.h5 --plot $(OUT)/fig5_shank.png --overwrite
	$(ORTHOSIS) identify-thigh-torso --data datasets/thigh_torso_excitation.h5 --config configs/identify/thigh_torso.yaml \
	  --out $(OUT)/thigh_torso.h5 --plot $(OUT)/fig7_thigh_torso.png --overwrite
	$(ORTHOSIS) assemble --shank $(OUT)/shank.h5 --thigh-torso $(OUT)/thigh_torso.h5 --ankle $(OUT)/ankle.h5 \
	  --config configs/paper/assemble.yaml --out $(OUT)/model_identified.h5 --overwrite
	$(ORTHOSIS) report $(OUT) --out $(OUT)/REPORT.md --overwrite
	@echo "wrote $(OUT)/REPORT.md"
	$(CHECK_DOCS)

# The README's and docs' result numbers against the results (each marked <!-- result: FILE KEY -->, see
# orthosis_cli/report/docnumbers.py): a stale one fails with its file:line, both values and the key; the
# last step of make reproduce. They quote the coarse run, so DESIGN, ROBUST or SAVABLE=fine skips it.
# python -m orthosis_cli.report.docnumbers $(OUT) --fix writes the results into the documents.
ifeq ($(DESIGN)$(ROBUST)$(SAVABLE),coarsecoarsecoarse)
CHECK_DOCS = $(BIN)/python -m orthosis_cli.report.docnumbers $(OUT) README.md 'docs/*.md'
else
CHECK_DOCS = @echo "check-docs: skipped (the docs quote DESIGN=coarse ROBUST=coarse SAVABLE=coarse)"
endif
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
# viability map; prints the fraction of the possible.  About 1.5 h on 2 cores.  Not part of make reproduce.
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
