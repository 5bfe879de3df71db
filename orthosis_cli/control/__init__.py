"""Controllers (Sect. 3), their linear analysis (Appendix 2) and pole-placement synthesis (Sect. 3.1, 4.1).

* :mod:`~orthosis_cli.control.kinds` -- the controller extension point: a kind's parameters, its
  law and how it packs into the compiled engine, registered once;
* :mod:`~orthosis_cli.control.controllers` -- the built-in kinds: MBC (Eq. 15), its linearisation
  (Eq. 16), linear state feedback (Eq. 25), passive; the spec and its reader;
* :mod:`~orthosis_cli.control.tracking` -- plan and track (``type: track``): a planned stand-up
  followed with time-varying LQR gains, the upright LQR after it;
* :mod:`~orthosis_cli.control.library` -- a plan library (``type: library``): the plans of the
  nearest planned starts, blended per run;
* :mod:`~orthosis_cli.control.recovery` -- Appendix 2's gains recovered inside Eq. 22's rounding, and
  the config of ``recover-gains``;
* :mod:`~orthosis_cli.control.linearize`, :mod:`~orthosis_cli.control.analysis` -- the closed loop
  linearised about upright;
* :mod:`~orthosis_cli.control.objective` -- J of Eq. 18-19; :mod:`~orthosis_cli.control.lqr` -- Eq. 24;
* pole placement: :mod:`~orthosis_cli.control.problems`, :mod:`~orthosis_cli.control.sampling`,
  :mod:`~orthosis_cli.control.multistart`, :mod:`~orthosis_cli.control.selection`,
  :mod:`~orthosis_cli.control.synthesis`.

Nothing here simulates the nonlinear plant (that is :mod:`orthosis_cli.sim`); the
nonlinear screen of synthesized gains is passed in as a callable.
"""
