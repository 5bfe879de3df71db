# The results manifest of make reproduce: which controllers it compares and under which names, the
# future-work variants and the ZMP hypotheses. The Makefile takes its lists from this file
# (python -m orthosis_cli.report.manifest LIST) and copies it into the results folder as manifest.yaml,
# which `orthosis report` reads: neither keeps its own list.
kind: orthosis/reproduce-manifest
# the results of each name below, as file stems (the .h5, .json and .png beside each other): the Makefile's
# targets (tests/test_reproduce_makefile.py keeps them equal) and what the report reads
files:
  grid: cmp_{name}_grid             # viability on the default grid (configs/paper/viability.yaml)
  held: cmp_{name}_held             # viability on the held-out grid
  sim: cmp_{name}_sim               # the crouch of Sect. 4.1
  analyze: cmp_{name}_analyze       # J and the linearised loop
  robustness: rob_{name}            # the robustness benchmark, with its robust viability map
  savable_grid: sav_cmp_{name}      # viability on the savable map's grid (the fraction of the possible)
  variant_sim: var_{plant}_{name}_sim           # plant: foot or nofoot (the foot spring off)
  variant_grid: var_{plant}_{name}_grid
  variant_robustness: var_{plant}_{name}_rob    # with the foot only
  variant_analyze: var_{plant}_{name}_analyze
  variant_rig: var_rig_{name}                   # the paper's MBC and the integral MBC on the rig, 5 s
  zmp_map: zmp_{hypothesis}_{controller}        # controller: the paper's mbc or lqr
# every controller on the shipped model (the files above); NAME.yaml in the results folder is the controller
compared:
  - {name: paper_mbc, structure: MBC, label: "paper's gains (Eq. 22)"}
  - {name: synth_mbc, structure: MBC, label: "pole placement, screened"}
  - {name: design_mbc, structure: MBC, label: "viability design"}
  - {name: paper_lqr, structure: LQR structure, label: "paper's gains (Eq. 25)"}
  - {name: synth_lqr, structure: LQR structure, label: "pole placement, screened"}
  - {name: design_lqr, structure: LQR structure, label: "viability design (P, D)"}
  - {name: plan_track, structure: plan and track, label: "plan library: the nearest savable starts' plans blended, TVLQR"}
# Sect. 6's future-work controllers with and without the foot spring (the variant_* files); shipped: the
# controller is configs/paper/NAME.yaml (the others are compared controllers already there)
variants:
  - {name: paper_mbc, label: "MBC, paper's gains (Eq. 22)"}
  - {name: paper_lqr, label: "LQR, paper's gains (Eq. 25)"}
  - {name: mbc_integral, label: "MBC + integral action", shipped: true}
  - {name: lqr_integral, label: "LQR + integral action", shipped: true}
  - {name: mbc_third, label: "MBC + third condition", shipped: true}
# Sect. 4.2's ZMP claim: viability options, none a default (docs/zmp_hypotheses.md); maps zmp_map above
zmp_hypotheses:
  - {name: base, what: "defaults (every failure judged over 5 s, the pendulum's 10.47 kg)", sets: []}
  - {name: a, what: "(a) a cell stops at its first failure", sets: [judging.stop_at_first_failure=true]}
  - {name: b, what: "(b) a knee stop at 3 deg of hyperextension (2000 Nm/rad, 20 Nm s/rad)", sets: [plant.knee_stop.enabled=true]}
  - {name: c, what: "(c) the ZMP with 24 kg carried (an 8-year-old)", sets: [judging.zmp_supported_mass_kg=24]}
  - {name: d, what: "(d) the ZMP judged only while the feet carry more than 60 N", sets: [judging.zmp_min_vertical_force_n=60]}
  - {name: e1, what: "(e) a 2 s horizon", sets: [duration_s=2.0]}
  - {name: e2, what: "(e) a wider grid: knee -60..0, hip -20..80 deg", sets: ["grid.knee_deg=[-60.0,0.0]", "grid.hip_deg=[-20.0,80.0]"]}
  - {name: ac, what: "(a) + (c)", sets: [judging.stop_at_first_failure=true, judging.zmp_supported_mass_kg=24]}
  - {name: bc, what: "(b) + (c)", sets: [plant.knee_stop.enabled=true, judging.zmp_supported_mass_kg=24]}
