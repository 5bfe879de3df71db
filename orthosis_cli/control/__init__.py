"""Controllers (Sect. 3), their linear analysis (Appendix 2) and pole-placement synthesis (Sect. 3.1, 4.1).

* :mod:`~orthosis_cli.control.controllers` -- MBC (Eq. 15), its linearisation (Eq. 16), linear state
  feedback (Eq. 25), passive;
* :mod:`~orthosis_cli.control.linearize`, :mod:`~orthosis_cli.control.analysis` -- the closed loop
  linearised about upright;
* :mod:`~orthosis_cli.control.objective` -- J of Eq. 18-19; :mod:`~orthosis_cli.control.lqr` -- Eq. 24;
* pole placement: :mod:`~orthosis_cli.control.problems`, :mod:`~orthosis_cli.control.sampling`,
  :mod:`~orthosis_cli.control.multistart`, :mod:`~orthosis_cli.control.selection`,
  :mod:`~orthosis_cli.control.synthesis`.

Nothing here simulates the nonlinear plant (that is :mod:`orthosis_cli.sim`); the
nonlinear screen of synthesized gains is passed in as a callable.
"""
