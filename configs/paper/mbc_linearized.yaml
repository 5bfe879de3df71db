# The MBC of Eq. 22 replaced by its linearisation about upright (Eq. 16 / 23),
# computed from the model at run time.
kind: orthosis/controller
schema_version: 1
type: linearized-mbc
description: "Linearised paper MBC (Eq. 16 with Eq. 22 gains)"
mbc:
  k_h0: -25.8
  k_h1: -0.38
  k_h2: 1.9
  k_k0: -13.2
  k_k1: 0.0
  k_k2: 1.1
  k_h: 2.8
  k_k: 19.4
