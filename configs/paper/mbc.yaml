# Momentum-based controller gains of Eq. 22 (Sect. 4.1).
kind: orthosis/controller
schema_version: 1
type: mbc
description: "Paper MBC gains (Eq. 22)"
mbc:
  k_h0: -25.8
  k_h1: -0.38
  k_h2: 1.9
  k_k0: -13.2
  k_k1: 0.0
  k_k2: 1.1
  k_h: 2.8
  k_k: 19.4
