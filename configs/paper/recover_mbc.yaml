# orthosis recover-gains: the MBC gains that give Appendix 2's eigenvalues, inside Eq. 22's rounding.
# Eq. 22 prints the gains rounded (one decimal; two on k_h1), so half a unit in the last printed digit
# bounds each true gain; Appendix 2 prints the eigenvalues of the synthesised loop.  Eight gains and six
# eigenvalues leave a two-dimensional family: the central member (the one deepest inside the rounding
# box) is written out, and each gain's range over the family inside the box is reported.
friction_mode: paper          # knee/hip damping c_k, c_h: the linearisation Table 7 implies the paper used
printed_gains:                # Eq. 22, in the order k_h0 k_h1 k_h2 k_k0 k_k1 k_k2 k_h k_k
  k_h0: -25.8
  k_h1: -0.38
  k_h2: 1.9
  k_k0: -13.2
  k_k1: 0.0
  k_k2: 1.1
  k_h: 2.8
  k_k: 19.4
half_widths:                  # half a unit in each printed gain's last digit
  k_h0: 0.05
  k_h1: 0.005
  k_h2: 0.05
  k_k0: 0.05
  k_k1: 0.05
  k_k2: 0.05
  k_h: 0.05
  k_k: 0.05
eigenvalues:                  # Appendix 2, as [real, imaginary] pairs (a complex one with its conjugate)
  - [-49.60, 0.0]
  - [-44.12, 0.0]
  - [-35.88, 0.0]
  - [-2.792, 0.0]
  - [-2.786, 0.2052]
  - [-2.786, -0.2052]
ranges: true                  # also bound each gain over the family inside the box (16 constrained solves)
# Eq. 25 (the LQR): whether some positive-definite weights (Q, R) make it the Riccati gain of the
# linearised plant, in each friction mode; the paper does not print its weights.
lqr:
  enabled: true
  P_nm_per_rad:
    - [51.0, 39.0, 20.0]
    - [-20.0, -12.0, 19.0]
  D_nm_s_per_rad:
    - [10.0, 8.2, 4.6]
    - [-6.2, -1.2, 2.2]
  friction_modes: [viscous, paper]
