# The MBC of Eq. 22 with integral action (beyond the paper: Sect. 5 saw a 5.8 deg hip error at rest,
# Sect. 6 names the missing integral term). u2 += k_ih * int(q1 - pi/2) dt, u3 += k_ik * int(q2) dt,
# with clamping anti-windup: the integrators hold while either command is at 17.2 Nm, and each integral
# stays within 0.02 rad s, so that the crouch's large initial error cannot wind them up.
# The integral gains come from a scan on configs/paper/model.yaml (docs/controllers.md); the
# augmented 8x8 loop is stable (orthosis analyze).
kind: orthosis/controller
schema_version: 1
type: mbc
description: "MBC of Eq. 22 with integral action on its two proportional errors"
mbc:
  k_h0: -25.8
  k_h1: -0.38
  k_h2: 1.9
  k_k0: -13.2
  k_k1: 0.0
  k_k2: 1.1
  k_h: 2.8
  k_k: 19.4
integral:
  k_ih: -30.0
  k_ik: 15.0
  state_limit_rad_s: 0.02
  torque_limit_nm: 17.2
