# MBC gains that give Appendix 2's eigenvalues exactly and round to Eq. 22.
#
# Derivation (orthosis recover-gains --model paper:model --config paper:recover_mbc): the closed loop
# linearised about upright is affine in the eight gains (Appendix 2, Table 7); in the `paper` friction
# mode (knee/hip damping c_k, c_h, the linearisation Table 7's constants imply) its characteristic
# polynomial is set equal to the one of Appendix 2's eigenvalues -49.60, -44.12, -35.88, -2.792,
# -2.786 +- 0.2052i.  Six equations in eight gains leave a two-dimensional family; this is its central
# member: the one with the smallest largest deviation from Eq. 22 in units of Eq. 22's rounding
# (+-0.05, +-0.005 on k_h1), 0.83 of the rounding here.  Every member places the same eigenvalues, so
# J (Eq. 18) is 3.9998 for all of them.  Gains to nine decimals: the three slow eigenvalues lie close
# together, so they are sensitive (six decimals move -2.792 to -2.791; eight are needed).  With the
# model assembled by Eq. 11 (Phi_1 2.84515 instead of Table 6's 2.8450) the fast ones move by 1 too: the
# recovery uses Table 6 as printed (configs/paper/model.yaml).  tests/test_recovery.py pins the eigenvalues to the
# printed digits and the rounding to Eq. 22.
kind: orthosis/controller
schema_version: 1
type: mbc
description: "MBC gains recovered from Appendix 2's eigenvalues inside Eq. 22's rounding"
mbc:
  k_h0: -25.798157012
  k_h1: -0.376479123
  k_h2: 1.874687016
  k_k0: -13.241256969
  k_k1: 0.013195994
  k_k2: 1.140913148
  k_h: 2.841256969
  k_k: 19.441256969
