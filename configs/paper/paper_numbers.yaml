# Every number the paper prints in Tables 3-7, Eq. 16, 22, 23 and 25, Appendices 1-2 and Sects. 2-6,
# with how the tool reproduces it (orthosis report: the section "Every number the paper prints").
# value: as printed.  get/args: how the reproduced value is computed from the artefacts of make reproduce
# (orthosis_cli/jobs/paper_numbers.py lists the getters).  tol: absolute tolerance (in the unit),
# rtol: relative; a number's own tol/rtol/reason override its group's.  reason: why a difference beyond
# the tolerance is expected; shown only where the difference exceeds it.
kind: orthosis/paper-numbers
schema_version: 1
groups:
- source: Table 1, Sect. 2
  title: Link lengths, actuators, identification settings (inputs the tool takes from the paper)
  how: the shipped configs
  tol: 0.0
  numbers:
  - {id: table1.L1, quantity: shank length L_1, value: 0.3, unit: m, get: config, args: {name: 'paper:model', path: links.shank_length_m}}
  - {id: table1.L2, quantity: thigh length L_2, value: 0.301, unit: m, get: config, args: {name: 'paper:model', path: links.thigh_length_m}}
  - {id: table1.L3, quantity: trunk length L_3, value: 0.472, unit: m, get: config, args: {name: 'paper:model', path: links.trunk_length_m}}
  - {id: sect2.transmission, quantity: transmission ratio, value: 40.6, unit: '-', get: config, args: {name: 'rig:truth', path: sensors.transmission_ratio}}
  - {id: sect2.peak_torque, quantity: short-duration actuator torque, value: 17.2, unit: Nm, get: config, args: {name: 'rig:rig', path: safety.torque_limit_nm}}
  - {id: sect2.continuous_torque, quantity: continuous actuator torque, value: 4.2, unit: Nm, get: config, args: {name: 'rig:rig', path: safety.continuous_torque_nm}}
  - {id: sect2.speed, quantity: actuator speed limit, value: 480, unit: deg/s, get: config, args: {name: 'rig:rig', path: safety.speed_limit_deg_per_s}}
  - {id: sect2.4.smoothing_shank, quantity: shank spline smoothing parameter 1 - 1e-8, value: 0.99999999, unit: '-', get: config, tol: 0.0, args: {name: 'identify:shank', path: smoothing_p}}
  - {id: sect2.5.smoothing_tt, quantity: thigh-torso spline smoothing parameter, value: 0.99, unit: '-', get: config, reason: 0.99 at the paper's (unstated) sample rate; the shipped config keeps the dataset's 1 kHz derivatives as smooth with 0.9999 (configs/identify/thigh_torso.yaml; --set smoothing_p=0.99 gives the paper's), args: {name: 'identify:thigh_torso', path: smoothing_p}}
  - {id: sect2.5.sign_width, quantity: sgn smoothing width of S_0.05, value: 0.05, unit: rad/s, get: config, args: {name: 'identify:thigh_torso', path: sign_smoothing_rad_per_s}}
  - {id: sect2.5.knee_amp, quantity: knee excitation amplitude, value: 6.0, unit: Nm, get: config, args: {name: 'rig:rig', path: experiments.thigh_torso_excitation.knee_amplitude_nm}}
  - {id: sect2.5.hip_amp, quantity: hip excitation amplitude, value: 2.5, unit: Nm, get: config, args: {name: 'rig:rig', path: experiments.thigh_torso_excitation.hip_amplitude_nm}}
  - {id: sect2.5.knee_cycles, quantity: knee cycles per period, value: 11, unit: '-', get: config, args: {name: 'rig:rig', path: experiments.thigh_torso_excitation.knee_cycles}}
  - {id: sect2.5.hip_cycles, quantity: hip cycles per period, value: 10, unit: '-', get: config, args: {name: 'rig:rig', path: experiments.thigh_torso_excitation.hip_cycles}}
  - {id: sect2.5.period, quantity: excitation period, value: 30, unit: s, get: config, args: {name: 'rig:rig', path: experiments.thigh_torso_excitation.period_s}}
  - {id: sect2.5.periods, quantity: periods combined, value: 4, unit: '-', get: config, args: {name: 'rig:rig', path: experiments.thigh_torso_excitation.periods}}
  - {id: sect2.6.mass, quantity: thigh-torso mass m_2 + m_3, value: 9.47, unit: kg, get: config, args: {name: 'paper:model', path: assumptions.thigh_torso_mass_kg}}
  - {id: sect4.1.settle_band, quantity: settling band, value: 2, unit: deg, get: config, args: {name: 'paper:simulate', path: thresholds.settle_band_deg}}
- source: Table 3
  title: Ankle stiffness model (Eq. 8)
  how: identify-ankle on datasets/ankle_load.h5 (ankle.h5)
  rtol: 0.05
  reason: identified from the shipped synthetic dataset (recorded on the virtual rig, whose truth is configs/rig/truth.yaml, with its sensor noise); the paper's own data are not available
  numbers:
  - {id: table3.k_p, quantity: k_p, value: 57.1, unit: Nm/rad, get: identified, args: {artefact: ankle.h5, field: k_p_nm_per_rad}}
  - {id: table3.k_d, quantity: k_d, value: 109, unit: Nm/rad, get: identified, args: {artefact: ankle.h5, field: k_d_nm_per_rad}}
  - {id: table3.theta_p, quantity: theta_p, value: -0.0593, unit: rad, get: identified, args: {artefact: ankle.h5, field: theta_p_rad}}
  - {id: table3.theta_d, quantity: theta_d, value: -0.0978, unit: rad, get: identified, args: {artefact: ankle.h5, field: theta_d_rad}}
  - {id: table3.theta_0, quantity: theta_0, value: -0.0665, unit: rad, get: identified, args: {artefact: ankle.h5, field: theta_0_rad}}
  - {id: table3.beta, quantity: beta, value: 0.0103, unit: rad, get: identified, args: {artefact: ankle.h5, field: beta_rad}}
- source: Sect. 2.3
  title: Ankle fit
  how: 'identify-ankle: RMS moment error'
  rtol: 0.5
  reason: the RMS error is that of the synthetic dataset's noise, not of the paper's measurement
  numbers:
  - {id: sect2.3.ankle_rms, quantity: RMS moment error, value: 0.13, unit: Nm, get: identified, args: {artefact: ankle.h5, field: rms_nm}}
- source: Table 4
  title: Shank model (Eq. 9)
  how: identify-shank on datasets/shank_release.h5 (shank.h5)
  rtol: 0.05
  reason: identified from the shipped synthetic dataset; the shank's mass moment is tiny (the release excites it weakly) and may be held from config (see the identification section)
  numbers:
  - {id: table4.m1x1, quantity: m_1 x_1, value: 0.00415, unit: kg m, get: identified, args: {artefact: shank.h5, field: mass_moment_kg_m}}
  - {id: table4.I1, quantity: I_1 + m_1 x_1^2, value: 0.00452, unit: kg m^2, get: identified, args: {artefact: shank.h5, field: inertia_kg_m2}}
  - {id: table4.d_ap, quantity: d_ap, value: 0.0176, unit: Nm s/rad, get: identified, args: {artefact: shank.h5, field: plantar_damping_nm_s_per_rad}}
  - {id: table4.d_ad, quantity: d_ad, value: 0.0266, unit: Nm s/rad, get: identified, args: {artefact: shank.h5, field: dorsi_damping_nm_s_per_rad}}
- source: Sect. 2.4
  title: Shank fit
  how: 'identify-shank: RMS moment error'
  rtol: 0.5
  reason: the RMS error is that of the synthetic dataset's noise, not of the paper's measurement
  numbers:
  - {id: sect2.4.shank_rms, quantity: RMS moment error, value: 0.042, unit: Nm, get: identified, args: {artefact: shank.h5, field: rms_nm}}
- source: Table 5
  title: Thigh-torso model (Eq. 10)
  how: identify-thigh-torso on datasets/thigh_torso_excitation.h5 (thigh_torso.h5)
  rtol: 0.05
  reason: identified from the shipped synthetic dataset; the friction and bias terms are small against the excitation torque, so their relative errors are the largest
  numbers:
  - {id: table5.m2x2, quantity: m_2 x_2 + m_3 L_2, value: 2.5714, unit: kg m, get: identified, args: {artefact: thigh_torso.h5, field: thigh_mass_moment_kg_m}}
  - {id: table5.I2, quantity: I_2 + m_2 x_2^2 + m_3 L_2^2, value: 0.7428, unit: kg m^2, get: identified, args: {artefact: thigh_torso.h5, field: thigh_inertia_kg_m2}}
  - {id: table5.m3x3, quantity: m_3 x_3, value: 1.1799, unit: kg m, get: identified, args: {artefact: thigh_torso.h5, field: trunk_mass_moment_kg_m}}
  - {id: table5.I3, quantity: I_3 + m_3 x_3^2, value: 0.3299, unit: kg m^2, get: identified, args: {artefact: thigh_torso.h5, field: trunk_inertia_kg_m2}}
  - {id: table5.d_k, quantity: d_k, value: 0.2652, unit: Nm s/rad, get: identified, args: {artefact: thigh_torso.h5, field: knee_viscous_nm_s_per_rad}}
  - {id: table5.d_h, quantity: d_h, value: 0.2228, unit: Nm s/rad, get: identified, args: {artefact: thigh_torso.h5, field: hip_viscous_nm_s_per_rad}}
  - {id: table5.c_k, quantity: c_k, value: 0.6882, unit: Nm, get: identified, args: {artefact: thigh_torso.h5, field: knee_coulomb_nm}}
  - {id: table5.c_h, quantity: c_h, value: 0.6038, unit: Nm, get: identified, args: {artefact: thigh_torso.h5, field: hip_coulomb_nm}}
  - {id: table5.b_k, quantity: b_k, value: 0.1615, unit: Nm, get: identified, args: {artefact: thigh_torso.h5, field: knee_bias_nm}}
  - {id: table5.b_h, quantity: b_h, value: -0.3126, unit: Nm, get: identified, args: {artefact: thigh_torso.h5, field: hip_bias_nm}}
- source: Sect. 2.5
  title: Thigh-torso fit
  how: 'identify-thigh-torso: RMS torque error per joint'
  rtol: 0.5
  reason: the RMS error is that of the synthetic dataset's noise, not of the paper's measurement
  numbers:
  - {id: sect2.5.knee_rms, quantity: 'RMS torque error, knee', value: 0.291, unit: Nm, get: identified, args: {artefact: thigh_torso.h5, field: rms_nm, index: 0}}
  - {id: sect2.5.hip_rms, quantity: 'RMS torque error, hip', value: 0.262, unit: Nm, get: identified, args: {artefact: thigh_torso.h5, field: rms_nm, index: 1}}
- source: Table 6
  title: Triple pendulum parameters (Eq. 11 from Tables 4-5)
  how: 'assemble: Eq. 11 from configs/paper/shank.yaml, thigh_torso.yaml (model.h5)'
  rtol: 0.0005
  numbers:
  - {id: table6.phi1, quantity: Phi_1, value: 2.845, unit: kg m, get: phi, args: {index: 1}}
  - {id: table6.phi2, quantity: Phi_2, value: 0.8568, unit: kg m^2, get: phi, args: {index: 2}}
  - {id: table6.phi3, quantity: Phi_3, value: 2.5714, unit: kg m, get: phi, args: {index: 3}}
  - {id: table6.phi4, quantity: Phi_4, value: 0.7428, unit: kg m^2, get: phi, args: {index: 4}}
  - {id: table6.phi5, quantity: Phi_5, value: 1.1799, unit: kg m, get: phi, args: {index: 5}}
  - {id: table6.phi6, quantity: Phi_6, value: 0.3299, unit: kg m^2, get: phi, args: {index: 6}}
  - {id: table6.phi7, quantity: Phi_7, value: 0.0176, unit: Nm s/rad, get: phi, args: {index: 7}}
  - {id: table6.phi8, quantity: Phi_8, value: 0.0266, unit: Nm s/rad, get: phi, args: {index: 8}}
  - {id: table6.phi9, quantity: Phi_9, value: 0.2652, unit: Nm s/rad, get: phi, args: {index: 9}}
  - {id: table6.phi10, quantity: Phi_10, value: 0.2228, unit: Nm s/rad, get: phi, args: {index: 10}}
  - {id: table6.phi11, quantity: Phi_11, value: 0.6882, unit: Nm, get: phi, args: {index: 11}}
  - {id: table6.phi12, quantity: Phi_12, value: 0.6038, unit: Nm, get: phi, args: {index: 12}}
  - {id: table6.phi13, quantity: Phi_13, value: 0.1615, unit: Nm, get: phi, args: {index: 13}}
  - {id: table6.phi14, quantity: Phi_14, value: -0.3126, unit: Nm, get: phi, args: {index: 14}}
- source: Table 7
  title: Linearised state matrix in terms of the gains (Appendix 2)
  how: 'table7(model.h5, friction_mode=paper): the affine closed loop''s coefficients'
  rtol: 0.01
  numbers:
  - {id: table7.k11.constant, quantity: 'k11: constant', value: -1351, unit: 1/s^2, get: table7, args: {entry: k11, term: constant}}
  - {id: table7.k11.k_k1, quantity: 'k11: multiplier of k_k1', value: 1403, unit: 1/s^2, get: table7, args: {entry: k11, term: k_k1}}
  - {id: table7.k11.k_h1, quantity: 'k11: multiplier of k_h1', value: -2485, unit: 1/s^2, get: table7, args: {entry: k11, term: k_h1}}
  - {id: table7.k11.k_h, quantity: 'k11: multiplier of k_h', value: -38.44, unit: 1/s^2, get: table7, args: {entry: k11, term: k_h}}
  - {id: table7.k12.constant, quantity: 'k12: constant', value: 678.4, unit: 1/s^2, get: table7, args: {entry: k12, term: constant}}
  - {id: table7.k12.k_k1, quantity: 'k12: multiplier of k_k1', value: 797.8, unit: 1/s^2, get: table7, args: {entry: k12, term: k_k1}}
  - {id: table7.k12.k_h1, quantity: 'k12: multiplier of k_h1', value: -1413, unit: 1/s^2, get: table7, args: {entry: k12, term: k_h1}}
  - {id: table7.k12.k_k, quantity: 'k12: multiplier of k_k', value: 21.7, unit: 1/s^2, get: table7, args: {entry: k12, term: k_k}}
  - {id: table7.k13.constant, quantity: 'k13: constant', value: 213.4, unit: 1/s^2, get: table7, args: {entry: k13, term: constant}}
  - {id: table7.k13.k_k1, quantity: 'k13: multiplier of k_k1', value: 250.9, unit: 1/s^2, get: table7, args: {entry: k13, term: k_k1}}
  - {id: table7.k13.k_h1, quantity: 'k13: multiplier of k_h1', value: -444.5, unit: 1/s^2, get: table7, args: {entry: k13, term: k_h1}}
  - {id: table7.k21.constant, quantity: 'k21: constant', value: 2814, unit: 1/s^2, get: table7, args: {entry: k21, term: constant}}
  - {id: table7.k21.k_k1, quantity: 'k21: multiplier of k_k1', value: -3295, unit: 1/s^2, get: table7, args: {entry: k21, term: k_k1}}
  - {id: table7.k21.k_h1, quantity: 'k21: multiplier of k_h1', value: 5355, unit: 1/s^2, get: table7, args: {entry: k21, term: k_h1}}
  - {id: table7.k21.k_h, quantity: 'k21: multiplier of k_h', value: 82.84, unit: 1/s^2, get: table7, args: {entry: k21, term: k_h}}
  - {id: table7.k22.constant, quantity: 'k22: constant', value: -1413, unit: 1/s^2, get: table7, args: {entry: k22, term: constant}}
  - {id: table7.k22.k_k1, quantity: 'k22: multiplier of k_k1', value: -1874, unit: 1/s^2, get: table7, args: {entry: k22, term: k_k1}}
  - {id: table7.k22.k_h1, quantity: 'k22: multiplier of k_h1', value: 3046, unit: 1/s^2, get: table7, args: {entry: k22, term: k_h1}}
  - {id: table7.k22.k_k, quantity: 'k22: multiplier of k_k', value: -50.97, unit: 1/s^2, get: table7, args: {entry: k22, term: k_k}}
  - {id: table7.k23.constant, quantity: 'k23: constant', value: -444.5, unit: 1/s^2, get: table7, args: {entry: k23, term: constant}}
  - {id: table7.k23.k_k1, quantity: 'k23: multiplier of k_k1', value: -589.4, unit: 1/s^2, get: table7, args: {entry: k23, term: k_k1}}
  - {id: table7.k23.k_h1, quantity: 'k23: multiplier of k_h1', value: 958.0, unit: 1/s^2, get: table7, args: {entry: k23, term: k_h1}}
  - {id: table7.k31.constant, quantity: 'k31: constant', value: -1589, unit: 1/s^2, get: table7, args: {entry: k31, term: constant}}
  - {id: table7.k31.k_k1, quantity: 'k31: multiplier of k_k1', value: 2619, unit: 1/s^2, get: table7, args: {entry: k31, term: k_k1}}
  - {id: table7.k31.k_h1, quantity: 'k31: multiplier of k_h1', value: -3295, unit: 1/s^2, get: table7, args: {entry: k31, term: k_h1}}
  - {id: table7.k31.k_h, quantity: 'k31: multiplier of k_h', value: -50.97, unit: 1/s^2, get: table7, args: {entry: k31, term: k_h}}
  - {id: table7.k32.constant, quantity: 'k32: constant', value: 797.8, unit: 1/s^2, get: table7, args: {entry: k32, term: constant}}
  - {id: table7.k32.k_k1, quantity: 'k32: multiplier of k_k1', value: 1490, unit: 1/s^2, get: table7, args: {entry: k32, term: k_k1}}
  - {id: table7.k32.k_h1, quantity: 'k32: multiplier of k_h1', value: -1874, unit: 1/s^2, get: table7, args: {entry: k32, term: k_h1}}
  - {id: table7.k32.k_k, quantity: 'k32: multiplier of k_k', value: 40.52, unit: 1/s^2, get: table7, args: {entry: k32, term: k_k}}
  - {id: table7.k33.constant, quantity: 'k33: constant', value: 250.9, unit: 1/s^2, get: table7, args: {entry: k33, term: constant}}
  - {id: table7.k33.k_k1, quantity: 'k33: multiplier of k_k1', value: 468.6, unit: 1/s^2, get: table7, args: {entry: k33, term: k_k1}}
  - {id: table7.k33.k_h1, quantity: 'k33: multiplier of k_h1', value: -589.4, unit: 1/s^2, get: table7, args: {entry: k33, term: k_h1}}
  - {id: table7.d11.constant, quantity: 'd11: constant', value: -0.4074, unit: 1/s, get: table7, args: {entry: d11, term: constant}}
  - {id: table7.d11.k_k0, quantity: 'd11: multiplier of k_k0', value: 106.1, unit: 1/s, get: table7, args: {entry: d11, term: k_k0}}
  - {id: table7.d11.k_k2, quantity: 'd11: multiplier of k_k2', value: 1403, unit: 1/s, get: table7, args: {entry: d11, term: k_k2}}
  - {id: table7.d11.k_h0, quantity: 'd11: multiplier of k_h0', value: -188.0, unit: 1/s, get: table7, args: {entry: d11, term: k_h0}}
  - {id: table7.d11.k_h2, quantity: 'd11: multiplier of k_h2', value: -2485, unit: 1/s, get: table7, args: {entry: d11, term: k_h2}}
  - {id: table7.d12.constant, quantity: 'd12: constant', value: 26.45, unit: 1/s, get: table7, args: {entry: d12, term: constant}}
  - {id: table7.d12.k_k0, quantity: 'd12: multiplier of k_k0', value: 63.12, unit: 1/s, get: table7, args: {entry: d12, term: k_k0}}
  - {id: table7.d12.k_k2, quantity: 'd12: multiplier of k_k2', value: 797.8, unit: 1/s, get: table7, args: {entry: d12, term: k_k2}}
  - {id: table7.d12.k_h0, quantity: 'd12: multiplier of k_h0', value: -111.8, unit: 1/s, get: table7, args: {entry: d12, term: k_h0}}
  - {id: table7.d12.k_h2, quantity: 'd12: multiplier of k_h2', value: -1413, unit: 1/s, get: table7, args: {entry: d12, term: k_h2}}
  - {id: table7.d13.constant, quantity: 'd13: constant', value: -13.1, unit: 1/s, get: table7, args: {entry: d13, term: constant}}
  - {id: table7.d13.k_k0, quantity: 'd13: multiplier of k_k0', value: 22.55, unit: 1/s, get: table7, args: {entry: d13, term: k_k0}}
  - {id: table7.d13.k_k2, quantity: 'd13: multiplier of k_k2', value: 250.9, unit: 1/s, get: table7, args: {entry: d13, term: k_k2}}
  - {id: table7.d13.k_h0, quantity: 'd13: multiplier of k_h0', value: -39.94, unit: 1/s, get: table7, args: {entry: d13, term: k_h0}}
  - {id: table7.d13.k_h2, quantity: 'd13: multiplier of k_h2', value: -444.5, unit: 1/s, get: table7, args: {entry: d13, term: k_h2}}
  - {id: table7.d21.constant, quantity: 'd21: constant', value: 0.8486, unit: 1/s, get: table7, args: {entry: d21, term: constant}}
  - {id: table7.d21.k_k0, quantity: 'd21: multiplier of k_k0', value: -249.3, unit: 1/s, get: table7, args: {entry: d21, term: k_k0}}
  - {id: table7.d21.k_k2, quantity: 'd21: multiplier of k_k2', value: -3295, unit: 1/s, get: table7, args: {entry: d21, term: k_k2}}
  - {id: table7.d21.k_h0, quantity: 'd21: multiplier of k_h0', value: 405.2, unit: 1/s, get: table7, args: {entry: d21, term: k_h0}}
  - {id: table7.d21.k_h2, quantity: 'd21: multiplier of k_h2', value: 5355, unit: 1/s, get: table7, args: {entry: d21, term: k_h2}}
  - {id: table7.d22.constant, quantity: 'd22: constant', value: -57.01, unit: 1/s, get: table7, args: {entry: d22, term: constant}}
  - {id: table7.d22.k_k0, quantity: 'd22: multiplier of k_k0', value: -148.2, unit: 1/s, get: table7, args: {entry: d22, term: k_k0}}
  - {id: table7.d22.k_k2, quantity: 'd22: multiplier of k_k2', value: -1874.0, unit: 1/s, get: table7, args: {entry: d22, term: k_k2}}
  - {id: table7.d22.k_h0, quantity: 'd22: multiplier of k_h0', value: 240.9, unit: 1/s, get: table7, args: {entry: d22, term: k_h0}}
  - {id: table7.d22.k_h2, quantity: 'd22: multiplier of k_h2', value: 3046, unit: 1/s, get: table7, args: {entry: d22, term: k_h2}}
  - {id: table7.d23.constant, quantity: 'd23: constant', value: 30.77, unit: 1/s, get: table7, args: {entry: d23, term: constant}}
  - {id: table7.d23.k_k0, quantity: 'd23: multiplier of k_k0', value: -52.96, unit: 1/s, get: table7, args: {entry: d23, term: k_k0}}
  - {id: table7.d23.k_k2, quantity: 'd23: multiplier of k_k2', value: -589.4, unit: 1/s, get: table7, args: {entry: d23, term: k_k2}}
  - {id: table7.d23.k_h0, quantity: 'd23: multiplier of k_h0', value: 86.08, unit: 1/s, get: table7, args: {entry: d23, term: k_h0}}
  - {id: table7.d23.k_h2, quantity: 'd23: multiplier of k_h2', value: 958.0, unit: 1/s, get: table7, args: {entry: d23, term: k_h2}}
  - {id: table7.d31.constant, quantity: 'd31: constant', value: -0.491, unit: 1/s, get: table7, rtol: 0.03, reason: 'd31''s constant implies an ankle damping of 0.0227 Nm s/rad where d11 and d21 (the same damping times other entries of M^-1) imply 0.0221: the paper disagrees with itself by 2.6%', args: {entry: d31, term: constant}}
  - {id: table7.d31.k_k0, quantity: 'd31: multiplier of k_k0', value: 198.2, unit: 1/s, get: table7, args: {entry: d31, term: k_k0}}
  - {id: table7.d31.k_k2, quantity: 'd31: multiplier of k_k2', value: 2619, unit: 1/s, get: table7, args: {entry: d31, term: k_k2}}
  - {id: table7.d31.k_h0, quantity: 'd31: multiplier of k_h0', value: -249.3, unit: 1/s, get: table7, args: {entry: d31, term: k_h0}}
  - {id: table7.d31.k_h2, quantity: 'd31: multiplier of k_h2', value: -3295, unit: 1/s, get: table7, args: {entry: d31, term: k_h2}}
  - {id: table7.d32.constant, quantity: 'd32: constant', value: 35.08, unit: 1/s, get: table7, args: {entry: d32, term: constant}}
  - {id: table7.d32.k_k0, quantity: 'd32: multiplier of k_k0', value: 117.8, unit: 1/s, get: table7, args: {entry: d32, term: k_k0}}
  - {id: table7.d32.k_k2, quantity: 'd32: multiplier of k_k2', value: 1490, unit: 1/s, get: table7, args: {entry: d32, term: k_k2}}
  - {id: table7.d32.k_h0, quantity: 'd32: multiplier of k_h0', value: -148.2, unit: 1/s, get: table7, args: {entry: d32, term: k_h0}}
  - {id: table7.d32.k_h2, quantity: 'd32: multiplier of k_h2', value: -1874, unit: 1/s, get: table7, args: {entry: d32, term: k_h2}}
  - {id: table7.d33.constant, quantity: 'd33: constant', value: -24.47, unit: 1/s, get: table7, args: {entry: d33, term: constant}}
  - {id: table7.d33.k_k0, quantity: 'd33: multiplier of k_k0', value: 42.1, unit: 1/s, get: table7, args: {entry: d33, term: k_k0}}
  - {id: table7.d33.k_k2, quantity: 'd33: multiplier of k_k2', value: 468.6, unit: 1/s, get: table7, args: {entry: d33, term: k_k2}}
  - {id: table7.d33.k_h0, quantity: 'd33: multiplier of k_h0', value: -52.96, unit: 1/s, get: table7, args: {entry: d33, term: k_h0}}
  - {id: table7.d33.k_h2, quantity: 'd33: multiplier of k_h2', value: -589.4, unit: 1/s, get: table7, args: {entry: d33, term: k_h2}}
- source: Table 7
  title: Values of the state matrix for the selected gains
  how: A of analyze (Eq. 22's gains, friction_mode=paper)
  rtol: 0.02
  reason: the value column follows from unrounded gains the paper does not print; Eq. 22's rounded gains move the entries by up to several hundred per cent (the rows are differences of large terms), and the column itself is not consistent with the printed eigenvalues (it gives -46.4±7.8i, -37.1, -2.80±0.69i, -2.47)
  numbers:
  - {id: table7.k11.value, quantity: 'k11: value', value: -513.1, unit: 1/s^2, get: table7_value, args: {entry: k11, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k12.value, quantity: 'k12: value', value: 1636.0, unit: 1/s^2, get: table7_value, args: {entry: k12, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k13.value, quantity: 'k13: value', value: 382.1, unit: 1/s^2, get: table7_value, args: {entry: k13, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k21.value, quantity: 'k21: value', value: 1007.0, unit: 1/s^2, get: table7_value, args: {entry: k21, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k22.value, quantity: 'k22: value', value: -3560.0, unit: 1/s^2, get: table7_value, args: {entry: k22, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k23.value, quantity: 'k23: value', value: -808.6, unit: 1/s^2, get: table7_value, args: {entry: k23, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k31.value, quantity: 'k31: value', value: -472.8, unit: 1/s^2, get: table7_value, args: {entry: k31, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k32.value, quantity: 'k32: value', value: 2299.0, unit: 1/s^2, get: table7_value, args: {entry: k32, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.k33.value, quantity: 'k33: value', value: 475.7, unit: 1/s^2, get: table7_value, args: {entry: k33, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d11.value, quantity: 'd11: value', value: 387.4, unit: 1/s, get: table7_value, args: {entry: d11, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d12.value, quantity: 'd12: value', value: 336.4, unit: 1/s, get: table7_value, args: {entry: d12, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d13.value, quantity: 'd13: value', value: 171.7, unit: 1/s, get: table7_value, args: {entry: d13, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d21.value, quantity: 'd21: value', value: -872.6, unit: 1/s, get: table7_value, args: {entry: d21, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d22.value, quantity: 'd22: value', value: -739.2, unit: 1/s, get: table7_value, args: {entry: d22, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d23.value, quantity: 'd23: value', value: -365.1, unit: 1/s, get: table7_value, args: {entry: d23, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d31.value, quantity: 'd31: value', value: 618.7, unit: 1/s, get: table7_value, args: {entry: d31, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d32.value, quantity: 'd32: value', value: 485.9, unit: 1/s, get: table7_value, args: {entry: d32, analysis: analyze_mbc_table7_mode.json}}
  - {id: table7.d33.value, quantity: 'd33: value', value: 213.8, unit: 1/s, get: table7_value, args: {entry: d33, analysis: analyze_mbc_table7_mode.json}}
- source: Table 7
  title: Values of the state matrix, from the gains recovered from Appendix 2's eigenvalues
  how: A of analyze (configs/paper/mbc_appendix2.yaml, friction_mode=paper)
  rtol: 0.02
  reason: the value column is not consistent with Appendix 2's eigenvalues (it gives -46.4±7.8i, -37.1, -2.80±0.69i, -2.47), so gains that place those eigenvalues cannot reproduce it as well
  numbers:
  - {id: table7.k11.value_recovered, quantity: 'k11: value, recovered gains', value: -513.1, unit: 1/s^2, get: table7_value, args: {entry: k11, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k12.value_recovered, quantity: 'k12: value, recovered gains', value: 1636.0, unit: 1/s^2, get: table7_value, args: {entry: k12, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k13.value_recovered, quantity: 'k13: value, recovered gains', value: 382.1, unit: 1/s^2, get: table7_value, args: {entry: k13, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k21.value_recovered, quantity: 'k21: value, recovered gains', value: 1007.0, unit: 1/s^2, get: table7_value, args: {entry: k21, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k22.value_recovered, quantity: 'k22: value, recovered gains', value: -3560.0, unit: 1/s^2, get: table7_value, args: {entry: k22, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k23.value_recovered, quantity: 'k23: value, recovered gains', value: -808.6, unit: 1/s^2, get: table7_value, args: {entry: k23, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k31.value_recovered, quantity: 'k31: value, recovered gains', value: -472.8, unit: 1/s^2, get: table7_value, args: {entry: k31, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k32.value_recovered, quantity: 'k32: value, recovered gains', value: 2299.0, unit: 1/s^2, get: table7_value, args: {entry: k32, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.k33.value_recovered, quantity: 'k33: value, recovered gains', value: 475.7, unit: 1/s^2, get: table7_value, args: {entry: k33, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d11.value_recovered, quantity: 'd11: value, recovered gains', value: 387.4, unit: 1/s, get: table7_value, args: {entry: d11, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d12.value_recovered, quantity: 'd12: value, recovered gains', value: 336.4, unit: 1/s, get: table7_value, args: {entry: d12, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d13.value_recovered, quantity: 'd13: value, recovered gains', value: 171.7, unit: 1/s, get: table7_value, args: {entry: d13, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d21.value_recovered, quantity: 'd21: value, recovered gains', value: -872.6, unit: 1/s, get: table7_value, args: {entry: d21, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d22.value_recovered, quantity: 'd22: value, recovered gains', value: -739.2, unit: 1/s, get: table7_value, args: {entry: d22, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d23.value_recovered, quantity: 'd23: value, recovered gains', value: -365.1, unit: 1/s, get: table7_value, args: {entry: d23, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d31.value_recovered, quantity: 'd31: value, recovered gains', value: 618.7, unit: 1/s, get: table7_value, args: {entry: d31, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d32.value_recovered, quantity: 'd32: value, recovered gains', value: 485.9, unit: 1/s, get: table7_value, args: {entry: d32, analysis: analyze_mbc_appendix2.json}}
  - {id: table7.d33.value_recovered, quantity: 'd33: value, recovered gains', value: 213.8, unit: 1/s, get: table7_value, args: {entry: d33, analysis: analyze_mbc_appendix2.json}}
- source: Eq. 16
  title: The MBC linearised about upright
  how: 'mbc_basis(model.h5): the law''s Jacobians as affine maps of the gains'
  tol: 0.5
  numbers:
  - {id: eq16.P11.k_h1, quantity: 'P11: multiplier of k_h1', value: 65, unit: Nm/rad, get: eq16, args: {matrix: P, row: 0, col: 0, term: k_h1}}
  - {id: eq16.P11.constant, quantity: 'P11: constant (gravity compensation)', value: -37, unit: Nm/rad, get: eq16, args: {matrix: P, row: 0, col: 0, term: constant}}
  - {id: eq16.P12.k_h1, quantity: 'P12: multiplier of k_h1', value: 37, unit: Nm/rad, get: eq16, args: {matrix: P, row: 0, col: 1, term: k_h1}}
  - {id: eq16.P12.constant, quantity: 'P12: constant (gravity compensation)', value: -37, unit: Nm/rad, get: eq16, args: {matrix: P, row: 0, col: 1, term: constant}}
  - {id: eq16.P13.k_h1, quantity: 'P13: multiplier of k_h1', value: 12, unit: Nm/rad, get: eq16, args: {matrix: P, row: 0, col: 2, term: k_h1}}
  - {id: eq16.P13.constant, quantity: 'P13: constant (gravity compensation)', value: -12, unit: Nm/rad, get: eq16, args: {matrix: P, row: 0, col: 2, term: constant}}
  - {id: eq16.P21.k_k1, quantity: 'P21: multiplier of k_k1', value: 65, unit: Nm/rad, get: eq16, args: {matrix: P, row: 1, col: 0, term: k_k1}}
  - {id: eq16.P21.constant, quantity: 'P21: constant (gravity compensation)', value: -12, unit: Nm/rad, get: eq16, args: {matrix: P, row: 1, col: 0, term: constant}}
  - {id: eq16.P22.k_k1, quantity: 'P22: multiplier of k_k1', value: 37, unit: Nm/rad, get: eq16, args: {matrix: P, row: 1, col: 1, term: k_k1}}
  - {id: eq16.P22.constant, quantity: 'P22: constant (gravity compensation)', value: -12, unit: Nm/rad, get: eq16, args: {matrix: P, row: 1, col: 1, term: constant}}
  - {id: eq16.P23.k_k1, quantity: 'P23: multiplier of k_k1', value: 12, unit: Nm/rad, get: eq16, args: {matrix: P, row: 1, col: 2, term: k_k1}}
  - {id: eq16.P23.constant, quantity: 'P23: constant (gravity compensation)', value: -12, unit: Nm/rad, get: eq16, args: {matrix: P, row: 1, col: 2, term: constant}}
  - {id: eq16.D11.k_h0, quantity: 'D11: multiplier of k_h0', value: 4.9, unit: Nm s/rad, get: eq16, tol: 0.05, args: {matrix: D, row: 0, col: 0, term: k_h0}}
  - {id: eq16.D11.k_h2, quantity: 'D11: multiplier of k_h2', value: 65, unit: Nm s/rad, get: eq16, args: {matrix: D, row: 0, col: 0, term: k_h2}}
  - {id: eq16.D12.k_h0, quantity: 'D12: multiplier of k_h0', value: 2.9, unit: Nm s/rad, get: eq16, tol: 0.05, args: {matrix: D, row: 0, col: 1, term: k_h0}}
  - {id: eq16.D12.k_h2, quantity: 'D12: multiplier of k_h2', value: 37, unit: Nm s/rad, get: eq16, args: {matrix: D, row: 0, col: 1, term: k_h2}}
  - {id: eq16.D13.k_h0, quantity: 'D13: multiplier of k_h0', value: 1.0, unit: Nm s/rad, get: eq16, tol: 0.05, args: {matrix: D, row: 0, col: 2, term: k_h0}}
  - {id: eq16.D13.k_h2, quantity: 'D13: multiplier of k_h2', value: 12, unit: Nm s/rad, get: eq16, args: {matrix: D, row: 0, col: 2, term: k_h2}}
  - {id: eq16.D21.k_k0, quantity: 'D21: multiplier of k_k0', value: 4.9, unit: Nm s/rad, get: eq16, tol: 0.05, args: {matrix: D, row: 1, col: 0, term: k_k0}}
  - {id: eq16.D21.k_k2, quantity: 'D21: multiplier of k_k2', value: 65, unit: Nm s/rad, get: eq16, args: {matrix: D, row: 1, col: 0, term: k_k2}}
  - {id: eq16.D22.k_k0, quantity: 'D22: multiplier of k_k0', value: 2.9, unit: Nm s/rad, get: eq16, tol: 0.05, args: {matrix: D, row: 1, col: 1, term: k_k0}}
  - {id: eq16.D22.k_k2, quantity: 'D22: multiplier of k_k2', value: 37, unit: Nm s/rad, get: eq16, args: {matrix: D, row: 1, col: 1, term: k_k2}}
  - {id: eq16.D23.k_k0, quantity: 'D23: multiplier of k_k0', value: 1.0, unit: Nm s/rad, get: eq16, tol: 0.05, args: {matrix: D, row: 1, col: 2, term: k_k0}}
  - {id: eq16.D23.k_k2, quantity: 'D23: multiplier of k_k2', value: 12, unit: Nm s/rad, get: eq16, args: {matrix: D, row: 1, col: 2, term: k_k2}}
- source: Eq. 22
  title: MBC gains
  how: 'the central member of the gains that place Appendix 2''s eigenvalues (recover-gains on Table 6, paper friction mode: recover_mbc.json)'
  numbers:
  - {id: eq22.k_h0, quantity: k_h0, value: -25.8, unit: '-', get: recovered, tol: 0.05, args: {gain: k_h0}}
  - {id: eq22.k_h1, quantity: k_h1, value: -0.38, unit: '-', get: recovered, tol: 0.005, args: {gain: k_h1}}
  - {id: eq22.k_h2, quantity: k_h2, value: 1.9, unit: '-', get: recovered, tol: 0.05, args: {gain: k_h2}}
  - {id: eq22.k_k0, quantity: k_k0, value: -13.2, unit: '-', get: recovered, tol: 0.05, args: {gain: k_k0}}
  - {id: eq22.k_k1, quantity: k_k1, value: 0.0, unit: '-', get: recovered, tol: 0.05, args: {gain: k_k1}}
  - {id: eq22.k_k2, quantity: k_k2, value: 1.1, unit: '-', get: recovered, tol: 0.05, args: {gain: k_k2}}
  - {id: eq22.k_h, quantity: k_h, value: 2.8, unit: Nm/rad, get: recovered, tol: 0.05, args: {gain: k_h}}
  - {id: eq22.k_k, quantity: k_k, value: 19.4, unit: Nm/rad, get: recovered, tol: 0.05, args: {gain: k_k}}
- source: Eq. 23
  title: The MBC of Eq. 22 as linear feedback (Eq. 16 with Eq. 22, sign-flipped)
  how: -P, -D of analyze (configs/paper/mbc.yaml)
  reason: Eq. 23 is Eq. 16 with the unrounded gains; the rounded Eq. 22 gains move entries that are differences of large terms (D11 = 4.9 k_h0 + 65 k_h2 changes by 3.5 for 0.05 in k_h2)
  numbers:
  - {id: eq23.P11, quantity: P11, value: 58, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc.json, matrix: P, row: 0, col: 0, sign: -1}}
  - {id: eq23.P12, quantity: P12, value: 51, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc.json, matrix: P, row: 0, col: 1, sign: -1}}
  - {id: eq23.P13, quantity: P13, value: 16, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc.json, matrix: P, row: 0, col: 2, sign: -1}}
  - {id: eq23.P21, quantity: P21, value: 11, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc.json, matrix: P, row: 1, col: 0, sign: -1}}
  - {id: eq23.P22, quantity: P22, value: -8.1, unit: Nm/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc.json, matrix: P, row: 1, col: 1, sign: -1}}
  - {id: eq23.P23, quantity: P23, value: 11, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc.json, matrix: P, row: 1, col: 2, sign: -1}}
  - {id: eq23.D11, quantity: D11, value: 5.0, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc.json, matrix: D, row: 0, col: 0, sign: -1}}
  - {id: eq23.D12, quantity: D12, value: 6.1, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc.json, matrix: D, row: 0, col: 1, sign: -1}}
  - {id: eq23.D13, quantity: D13, value: 5.1, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc.json, matrix: D, row: 0, col: 2, sign: -1}}
  - {id: eq23.D21, quantity: D21, value: -8.9, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc.json, matrix: D, row: 1, col: 0, sign: -1}}
  - {id: eq23.D22, quantity: D22, value: -3.4, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc.json, matrix: D, row: 1, col: 1, sign: -1}}
  - {id: eq23.D23, quantity: D23, value: 0.58, unit: Nm s/rad, get: jacobian, tol: 0.005, args: {analysis: analyze_mbc.json, matrix: D, row: 1, col: 2, sign: -1}}
- source: Eq. 23
  title: Eq. 23 from the gains recovered from Appendix 2
  how: -P, -D of analyze (configs/paper/mbc_appendix2.yaml)
  reason: the family of gains that place Appendix 2's eigenvalues is two-dimensional and Eq. 23 pins one member only to its rounding; the shipped member need not be the paper's
  numbers:
  - {id: eq23.P11.recovered, quantity: 'P11, recovered gains', value: 58, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc_appendix2.json, matrix: P, row: 0, col: 0, sign: -1}}
  - {id: eq23.P12.recovered, quantity: 'P12, recovered gains', value: 51, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc_appendix2.json, matrix: P, row: 0, col: 1, sign: -1}}
  - {id: eq23.P13.recovered, quantity: 'P13, recovered gains', value: 16, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc_appendix2.json, matrix: P, row: 0, col: 2, sign: -1}}
  - {id: eq23.P21.recovered, quantity: 'P21, recovered gains', value: 11, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc_appendix2.json, matrix: P, row: 1, col: 0, sign: -1}}
  - {id: eq23.P22.recovered, quantity: 'P22, recovered gains', value: -8.1, unit: Nm/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc_appendix2.json, matrix: P, row: 1, col: 1, sign: -1}}
  - {id: eq23.P23.recovered, quantity: 'P23, recovered gains', value: 11, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_mbc_appendix2.json, matrix: P, row: 1, col: 2, sign: -1}}
  - {id: eq23.D11.recovered, quantity: 'D11, recovered gains', value: 5.0, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc_appendix2.json, matrix: D, row: 0, col: 0, sign: -1}}
  - {id: eq23.D12.recovered, quantity: 'D12, recovered gains', value: 6.1, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc_appendix2.json, matrix: D, row: 0, col: 1, sign: -1}}
  - {id: eq23.D13.recovered, quantity: 'D13, recovered gains', value: 5.1, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc_appendix2.json, matrix: D, row: 0, col: 2, sign: -1}}
  - {id: eq23.D21.recovered, quantity: 'D21, recovered gains', value: -8.9, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc_appendix2.json, matrix: D, row: 1, col: 0, sign: -1}}
  - {id: eq23.D22.recovered, quantity: 'D22, recovered gains', value: -3.4, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_mbc_appendix2.json, matrix: D, row: 1, col: 1, sign: -1}}
  - {id: eq23.D23.recovered, quantity: 'D23, recovered gains', value: 0.58, unit: Nm s/rad, get: jacobian, tol: 0.005, args: {analysis: analyze_mbc_appendix2.json, matrix: D, row: 1, col: 2, sign: -1}}
- source: Eq. 25
  title: LQR gains
  how: '-P, -D of the project''s own LQR synthesis (synthesize --type lqr, seed 0: synth_lqr.yaml)'
  reason: 'the paper does not give its weights, and Eq. 18''s objective has many local minima (Sect. 4.1): the project''s synthesis finds its own LQR; whether any weights give Eq. 25 is in the Appendix 2 / Eq. 25 section'
  numbers:
  - {id: eq25.P11, quantity: P11, value: 51, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: P, row: 0, col: 0, sign: -1}}
  - {id: eq25.P12, quantity: P12, value: 39, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: P, row: 0, col: 1, sign: -1}}
  - {id: eq25.P13, quantity: P13, value: 20, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: P, row: 0, col: 2, sign: -1}}
  - {id: eq25.P21, quantity: P21, value: -20, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: P, row: 1, col: 0, sign: -1}}
  - {id: eq25.P22, quantity: P22, value: -12, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: P, row: 1, col: 1, sign: -1}}
  - {id: eq25.P23, quantity: P23, value: 19, unit: Nm/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: P, row: 1, col: 2, sign: -1}}
  - {id: eq25.D11, quantity: D11, value: 10, unit: Nm s/rad, get: jacobian, tol: 0.5, args: {analysis: analyze_synth_lqr.json, matrix: D, row: 0, col: 0, sign: -1}}
  - {id: eq25.D12, quantity: D12, value: 8.2, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_synth_lqr.json, matrix: D, row: 0, col: 1, sign: -1}}
  - {id: eq25.D13, quantity: D13, value: 4.6, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_synth_lqr.json, matrix: D, row: 0, col: 2, sign: -1}}
  - {id: eq25.D21, quantity: D21, value: -6.2, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_synth_lqr.json, matrix: D, row: 1, col: 0, sign: -1}}
  - {id: eq25.D22, quantity: D22, value: -1.2, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_synth_lqr.json, matrix: D, row: 1, col: 1, sign: -1}}
  - {id: eq25.D23, quantity: D23, value: 2.2, unit: Nm s/rad, get: jacobian, tol: 0.05, args: {analysis: analyze_synth_lqr.json, matrix: D, row: 1, col: 2, sign: -1}}
- source: Eq. 25
  title: Eq. 25 as the Riccati gain of positive-definite weights fitted to it (paper friction mode)
  how: 'recover-gains: weights (Q, R) fitted to Eq. 25''s rounding, then their Riccati gain (recover_mbc.json); a consistency check, not an independent derivation'
  reason: no positive-definite weights found whose Riccati gain rounds to Eq. 25 in this friction mode
  numbers:
  - {id: eq25.P11.lqr_fit, quantity: 'P11, Riccati gain of fitted weights', value: 51, unit: Nm/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.0.0}}
  - {id: eq25.P12.lqr_fit, quantity: 'P12, Riccati gain of fitted weights', value: 39, unit: Nm/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.0.1}}
  - {id: eq25.P13.lqr_fit, quantity: 'P13, Riccati gain of fitted weights', value: 20, unit: Nm/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.0.2}}
  - {id: eq25.P21.lqr_fit, quantity: 'P21, Riccati gain of fitted weights', value: -20, unit: Nm/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.1.0}}
  - {id: eq25.P22.lqr_fit, quantity: 'P22, Riccati gain of fitted weights', value: -12, unit: Nm/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.1.1}}
  - {id: eq25.P23.lqr_fit, quantity: 'P23, Riccati gain of fitted weights', value: 19, unit: Nm/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.1.2}}
  - {id: eq25.D11.lqr_fit, quantity: 'D11, Riccati gain of fitted weights', value: 10, unit: Nm s/rad, get: result, tol: 0.5, args: {file: recover_mbc.json, path: lqr.paper.fit_K.0.3}}
  - {id: eq25.D12.lqr_fit, quantity: 'D12, Riccati gain of fitted weights', value: 8.2, unit: Nm s/rad, get: result, tol: 0.05, args: {file: recover_mbc.json, path: lqr.paper.fit_K.0.4}}
  - {id: eq25.D13.lqr_fit, quantity: 'D13, Riccati gain of fitted weights', value: 4.6, unit: Nm s/rad, get: result, tol: 0.05, args: {file: recover_mbc.json, path: lqr.paper.fit_K.0.5}}
  - {id: eq25.D21.lqr_fit, quantity: 'D21, Riccati gain of fitted weights', value: -6.2, unit: Nm s/rad, get: result, tol: 0.05, args: {file: recover_mbc.json, path: lqr.paper.fit_K.1.3}}
  - {id: eq25.D22.lqr_fit, quantity: 'D22, Riccati gain of fitted weights', value: -1.2, unit: Nm s/rad, get: result, tol: 0.05, args: {file: recover_mbc.json, path: lqr.paper.fit_K.1.4}}
  - {id: eq25.D23.lqr_fit, quantity: 'D23, Riccati gain of fitted weights', value: 2.2, unit: Nm s/rad, get: result, tol: 0.05, args: {file: recover_mbc.json, path: lqr.paper.fit_K.1.5}}
- source: Appendix 1
  title: Null space of L = L'' = 0 at upright
  how: nullspace_ratios of Table 6 as printed (configs/paper/model.yaml), and of the assembled model.h5
  tol: 5.0e-05
  reason: the assembled model's Phi carry more digits than Table 6 prints (Phi_1 2.84515 against 2.8450); Table 6 as printed gives the ratios exactly
  numbers:
  - {id: appendix1.qd2_qd1, quantity: qdot2/qdot1, value: -2.3243, unit: '-', get: nullspace, args: {which: 2, model: 'paper:model'}}
  - {id: appendix1.qd3_qd1, quantity: qdot3/qdot1, value: 1.7993, unit: '-', get: nullspace, args: {which: 3, model: 'paper:model'}}
  - {id: appendix1.qd2_qd1.assembled, quantity: 'qdot2/qdot1, assembled model', value: -2.3243, unit: '-', get: nullspace, tol: 0.0005, args: {which: 2}}
  - {id: appendix1.qd3_qd1.assembled, quantity: 'qdot3/qdot1, assembled model', value: 1.7993, unit: '-', get: nullspace, tol: 0.001, args: {which: 3}}
- source: Appendix 2
  title: Closed-loop eigenvalues, Eq. 22's gains
  how: eigenvalues of analyze (configs/paper/mbc.yaml, friction_mode=paper), sorted by real part
  reason: Eq. 22's gains are rounded; the eigenvalues are sensitive to them (see the Appendix 2 section, where gains inside the rounding give these eigenvalues exactly)
  numbers:
  - {id: appendix2.lambda1.eq22, quantity: lambda1, value: -49.6, unit: 1/s, get: eigenvalue, tol: 0.005, args: {analysis: analyze_mbc_table7_mode.json, index: 0, part: re}}
  - {id: appendix2.lambda2.eq22, quantity: lambda2, value: -44.12, unit: 1/s, get: eigenvalue, tol: 0.005, args: {analysis: analyze_mbc_table7_mode.json, index: 1, part: re}}
  - {id: appendix2.lambda3.eq22, quantity: lambda3, value: -35.88, unit: 1/s, get: eigenvalue, tol: 0.005, args: {analysis: analyze_mbc_table7_mode.json, index: 2, part: re}}
  - {id: appendix2.lambda4.eq22, quantity: lambda4, value: -2.792, unit: 1/s, get: eigenvalue, tol: 0.0005, args: {analysis: analyze_mbc_table7_mode.json, index: 3, part: re}}
  - {id: appendix2.lambda56_re.eq22, quantity: lambda56_re, value: -2.786, unit: 1/s, get: eigenvalue, tol: 0.0005, args: {analysis: analyze_mbc_table7_mode.json, index: 4, part: re}}
  - {id: appendix2.lambda56_im.eq22, quantity: Im lambda56_im, value: 0.2052, unit: 1/s, get: eigenvalue, tol: 5.0e-05, args: {analysis: analyze_mbc_table7_mode.json, index: 4, part: im}}
- source: Appendix 2
  title: Closed-loop eigenvalues, gains recovered from them
  how: eigenvalues of analyze (configs/paper/mbc_appendix2.yaml, friction_mode=paper)
  reason: the shipped gains are rounded to six decimals
  numbers:
  - {id: appendix2.lambda1.recovered, quantity: lambda1, value: -49.6, unit: 1/s, get: eigenvalue, tol: 0.005, args: {analysis: analyze_mbc_appendix2.json, index: 0, part: re}}
  - {id: appendix2.lambda2.recovered, quantity: lambda2, value: -44.12, unit: 1/s, get: eigenvalue, tol: 0.005, args: {analysis: analyze_mbc_appendix2.json, index: 1, part: re}}
  - {id: appendix2.lambda3.recovered, quantity: lambda3, value: -35.88, unit: 1/s, get: eigenvalue, tol: 0.005, args: {analysis: analyze_mbc_appendix2.json, index: 2, part: re}}
  - {id: appendix2.lambda4.recovered, quantity: lambda4, value: -2.792, unit: 1/s, get: eigenvalue, tol: 0.0005, args: {analysis: analyze_mbc_appendix2.json, index: 3, part: re}}
  - {id: appendix2.lambda56_re.recovered, quantity: lambda56_re, value: -2.786, unit: 1/s, get: eigenvalue, tol: 0.0005, args: {analysis: analyze_mbc_appendix2.json, index: 4, part: re}}
  - {id: appendix2.lambda56_im.recovered, quantity: Im lambda56_im, value: 0.2052, unit: 1/s, get: eigenvalue, tol: 5.0e-05, args: {analysis: analyze_mbc_appendix2.json, index: 4, part: im}}
- source: Sect. 3.1
  title: Objective and limits (Eq. 18-19)
  how: the shipped configs
  tol: 0.0
  numbers:
  - {id: sect3.1.w_R, quantity: w_R, value: 10, unit: '-', get: config, args: {name: 'paper:synthesize_mbc', path: objective.w_real}}
  - {id: sect3.1.w_I, quantity: w_I, value: 1, unit: '-', get: config, args: {name: 'paper:synthesize_mbc', path: objective.w_imag}}
  - {id: sect3.1.P_limit, quantity: P limit, value: 100, unit: Nm/rad, get: config, args: {name: 'paper:synthesize_mbc', path: objective.p_limit_nm_per_rad}}
  - {id: sect3.1.D_limit, quantity: D limit, value: 10, unit: Nm s/rad, get: config, args: {name: 'paper:synthesize_mbc', path: objective.d_limit_nm_s_per_rad}}
- source: Sect. 4.1
  title: Synthesis settings
  how: the shipped configs
  tol: 0.0
  numbers:
  - {id: sect4.1.starts, quantity: starts of the MBC synthesis, value: 100, unit: '-', get: config, args: {name: 'paper:synthesize_mbc', path: starts}}
  - {id: sect4.1.bound_lo, quantity: 'decision variables, lower bound', value: -100, unit: '-', get: config, args: {name: 'paper:synthesize_mbc', path: bounds, index: 0}}
  - {id: sect4.1.bound_hi, quantity: 'decision variables, upper bound', value: 100, unit: '-', get: config, args: {name: 'paper:synthesize_mbc', path: bounds, index: 1}}
  - {id: sect4.1.lqr_variables, quantity: LQR decision variables, value: 24, unit: '-', get: lqr_variables}
- source: Sect. 4.1
  title: Crouched initial condition and support region
  how: configs/paper/simulate.yaml; the ankle by Eq. 21; the model's support region
  numbers:
  - {id: sect4.1.ic_ankle, quantity: ankle (q1 - pi/2), value: 4, unit: deg, get: balanced_ankle, tol: 0.5, args: {knee_deg: -23.6, hip_deg: 54.0}}
  - {id: sect4.1.ic_knee, quantity: knee, value: -23.6, unit: deg, get: config, tol: 0.0, args: {name: 'paper:simulate', path: initial.knee_deg}}
  - {id: sect4.1.ic_hip, quantity: hip, value: 54.0, unit: deg, get: config, tol: 0.0, args: {name: 'paper:simulate', path: initial.hip_deg}}
  - {id: sect4.1.support_heel, quantity: 'support region, heel', value: -35, unit: mm, get: support, tol: 0.0, args: {edge: heel}}
  - {id: sect4.1.support_toe, quantity: 'support region, toes', value: 110, unit: mm, get: support, tol: 0.0, args: {edge: toe}}
- source: Sect. 4.1
  title: Crouch-to-stand in simulation
  how: simulate from the crouch, full friction and bias, 5 s (sim_*.json)
  numbers:
  - {id: sect4.1.mbc_peak, quantity: MBC peak torque, value: 15.5, unit: Nm, get: result, tol: 0.5, args: {file: sim_mbc.json, path: peak_torque_nm}}
  - {id: sect4.1.mbc_peak_recovered, quantity: 'MBC peak torque, recovered gains', value: 15.5, unit: Nm, get: result, tol: 0.5, args: {file: sim_mbc_appendix2.json, path: peak_torque_nm}}
  - {id: sect4.1.lqr_peak, quantity: LQR peak torque, value: 21.3, unit: Nm, get: result, tol: 0.5, args: {file: sim_lqr.json, path: peak_torque_nm}}
  - {id: sect4.1.mbc_settling, quantity: MBC settling (2 deg), value: 2.7, unit: s, get: result, tol: 0.3, reason: 'with Coulomb friction and bias the hip comes to rest near 2 deg, at the edge of the band: settling is decided by the friction model (the frictionless row is the comparison)', args: {file: sim_mbc.json, path: settling_time_s}}
  - {id: sect4.1.mbc_settling_frictionless, quantity: 'MBC settling (2 deg), frictionless plant', value: 2.7, unit: s, get: result, tol: 0.3, reason: the paper does not say which plant its settling time comes from, args: {file: sim_mbc_frictionless.json, path: settling_time_s}}
  - {id: sect4.1.mbc_settling_recovered, quantity: 'MBC settling (2 deg), recovered gains', value: 2.7, unit: s, get: result, tol: 0.3, reason: 'as for Eq. 22''s gains: the hip rests near the band''s edge under Coulomb friction and bias', args: {file: sim_mbc_appendix2.json, path: settling_time_s}}
  - {id: sect4.1.lqr_settling, quantity: LQR settling (2 deg), value: 0.5, unit: s, get: result, tol: 0.2, reason: Eq. 25's law is rounded to two digits and the paper's plant may differ in friction; the slow tail is the hip's approach under Coulomb friction, args: {file: sim_lqr.json, path: settling_time_s}}
  - {id: sect4.1.mbc_zmp_outside, quantity: MBC time with the ZMP outside the support (none reported), value: 0, unit: s, get: result, tol: 0.0, reason: with the pendulum's own 10.47 kg the ZMP leaves at the heel; the paper's claim needs about 23 kg carried (see the ZMP table), args: {file: sim_mbc.json, path: zmp_time_outside_s}}
  - {id: sect4.1.lqr_zmp_outside, quantity: LQR time with the ZMP outside the support (none reported), value: 0, unit: s, get: result, tol: 0.0, reason: with the pendulum's own 10.47 kg the ZMP leaves at the heel; the paper's claim needs about 23 kg carried (see the ZMP table), args: {file: sim_lqr.json, path: zmp_time_outside_s}}
  - {id: sect4.1.mbc_zmp_outside_24kg, quantity: 'MBC time with the ZMP outside, 24 kg carried', value: 0, unit: s, get: result, tol: 0.0, args: {file: sim_mbc_24kg.json, path: zmp_time_outside_s}}
  - {id: sect4.1.lqr_zmp_outside_24kg, quantity: 'LQR time with the ZMP outside, 24 kg carried', value: 0, unit: s, get: result, tol: 0.0, args: {file: sim_lqr_24kg.json, path: zmp_time_outside_s}}
- source: Sect. 4.2
  title: Regions of viability (default grid, configs/paper/viability.yaml)
  how: viability maps (viability_*.h5)
  numbers:
  - {id: sect4.2.hyper_threshold, quantity: knee hyperextension failure, value: 2, unit: deg, get: config, tol: 0.0, args: {name: 'paper:viability', path: thresholds.hyperextension_deg}}
  - {id: sect4.2.destab_threshold, quantity: destabilised beyond, value: 95, unit: deg, get: config, tol: 0.0, args: {name: 'paper:viability', path: thresholds.destabilised_deg}}
  - {id: sect4.2.mbc_hyper, quantity: MBC cells that hyperextend, value: 30, unit: '%', get: map, tol: 5.0, reason: 'the paper does not give its grid, horizon or plant options; the fraction depends on the grid''s extent', args: {file: viability_mbc.h5, stat: hyperextension}}
  - {id: sect4.2.lqr_hyper, quantity: LQR cells that hyperextend, value: 44, unit: '%', get: map, tol: 5.0, reason: 'the paper does not give its grid, horizon or plant options; the fraction depends on the grid''s extent', args: {file: viability_lqr.h5, stat: hyperextension}}
  - {id: sect4.2.mbc_destab, quantity: MBC cells destabilised, value: 0, unit: '%', get: map, tol: 0.0, args: {file: viability_mbc.h5, stat: destabilised}}
  - {id: sect4.2.lqr_destab, quantity: LQR cells destabilised, value: 0, unit: '%', get: map, tol: 0.0, args: {file: viability_lqr.h5, stat: destabilised}}
  - {id: sect4.2.lqr_zmp, quantity: LQR cells with a ZMP exit, value: 0, unit: '%', get: map, tol: 0.0, reason: 'with the pendulum''s own mass most exits follow the knee''s snap into hyperextension, where the feet unload; see the ZMP-hypotheses section for what reproduces the paper''s description', args: {file: viability_lqr.h5, stat: zmp}}
  - {id: sect4.2.mbc_peak, quantity: MBC peak torque over the map, value: 19, unit: Nm, get: map, tol: 1.0, reason: 'the maximum over the map depends on the grid''s extent, which the paper does not give', args: {file: viability_mbc.h5, stat: peak_torque}}
  - {id: sect4.2.lqr_peak, quantity: LQR peak torque over the map, value: 23, unit: Nm, get: map, tol: 1.0, reason: 'the maximum over the map depends on the grid''s extent, which the paper does not give', args: {file: viability_lqr.h5, stat: peak_torque}}
- source: Sect. 5
  title: Experiment on the dummy, against the virtual rig
  how: run-rig crouch-to-stand from the Sect. 5 start with added Coulomb friction (rig_sect5_*.h5, truth trace, left leg)
  reason: the experiment's initial condition is not given (only that it lies outside the viability grid), nor how much friction was added; the virtual rig runs one guess at both (knee -30, hip 80 deg; the Makefile's SECT5_RIG; see the Sect. 5 section)
  numbers:
  - {id: sect5.chatter_hz, quantity: motor chatter frequency, value: 43, unit: Hz, get: config, tol: 0.0, args: {name: 'rig:truth', path: chatter.frequency_hz}}
  - {id: sect5.mbc_peak_hip, quantity: MBC peak hip torque (commanded), value: 59.4, unit: Nm, get: rig_trace, tol: 6.0, args: {file: rig_sect5_mbc.h5, stat: peak_hip_command_nm}}
  - {id: sect5.lqr_peak_hip, quantity: LQR peak hip torque (commanded), value: 45.6, unit: Nm, get: rig_trace, tol: 4.6, args: {file: rig_sect5_lqr.h5, stat: peak_hip_command_nm}}
  - {id: sect5.mbc_zmp_exit, quantity: 'MBC ZMP exit, first time', value: 0.34, unit: s, get: rig_trace, tol: 0.05, args: {file: rig_sect5_mbc.h5, stat: zmp_first_exit_s}}
  - {id: sect5.mbc_zmp_exit_duration, quantity: 'MBC ZMP exit, duration', value: 0.05, unit: s, get: rig_trace, tol: 0.02, args: {file: rig_sect5_mbc.h5, stat: zmp_exit_duration_s}}
  - {id: sect5.lqr_zmp_exit_duration, quantity: 'LQR ZMP exit, duration (none reported)', value: 0, unit: s, get: rig_trace, tol: 0.0, args: {file: rig_sect5_lqr.h5, stat: zmp_exit_duration_s}}
  - {id: sect5.mbc_steady, quantity: MBC time to steady state, value: 1.7, unit: s, get: rig_trace, tol: 0.3, args: {file: rig_sect5_mbc.h5, stat: steady_time_s}}
  - {id: sect5.lqr_steady, quantity: LQR time to steady state, value: 2.9, unit: s, get: rig_trace, tol: 0.3, args: {file: rig_sect5_lqr.h5, stat: steady_time_s}}
  - {id: sect5.mbc_final_hip, quantity: MBC hip at steady state, value: 5.8, unit: deg, get: rig_trace, tol: 1.0, args: {file: rig_sect5_mbc.h5, stat: final_hip_deg}}
  - {id: sect5.lqr_final_hip, quantity: LQR hip at steady state, value: 1.9, unit: deg, get: rig_trace, tol: 1.0, args: {file: rig_sect5_lqr.h5, stat: final_hip_deg}}
- source: Sect. 6
  title: 'Discussion: the MBC from the crouch of Sect. 4.1 on the dummy'
  how: run-rig crouch-to-stand from Sect. 4.1's crouch, every non-ideality on, 30 s (rig_long_mbc_rigid.h5)
  numbers:
  - {id: sect6.hip_oscillation, quantity: 'MBC hip oscillation amplitude ("upwards of 30 deg", sometimes)', value: 30, unit: deg, get: rig_trace, tol: 5.0, reason: the virtual rig's chatter (configs/rig/truth.yaml) and added friction do not excite a large hip oscillation from this crouch; the paper saw it only sometimes, args: {file: rig_long_mbc_rigid.h5, stat: hip_oscillation_deg}}
