# The MBC of Eq. 22 with the third condition (beyond the paper, Sect. 6's fourth limitation): L = 0
# and L'' = 0 leave the link velocity free along r x s (r, s the coefficients of omega in L and L''),
# so u2 += k_nu_knee * nu and u3 += k_nu_hip * nu with nu = (r x s) . omega / (|r| |s|) act on that
# motion; L = L'' = nu = 0 only at rest. The gains from a scan on the frictionless plant of
# configs/paper/model.yaml, where the paper's gains hyperextend the knee by 12 deg (docs/controllers.md).
kind: orthosis/controller
schema_version: 1
type: mbc
description: "MBC of Eq. 22 with the third condition"
mbc:
  k_h0: -25.8
  k_h1: -0.38
  k_h2: 1.9
  k_k0: -13.2
  k_k1: 0.0
  k_k2: 1.1
  k_h: 2.8
  k_k: 19.4
third_condition:
  k_nu_knee: -10.0
  k_nu_hip: 10.0
