"""Controller design against the nonlinear plant: what ``orthosis synthesize`` runs.

This package sits above :mod:`orthosis_cli.control` (controllers, their
linearisation, pole placement) and :mod:`orthosis_cli.sim` (the simulator and
its batch engine), and joins the two:

* :mod:`~orthosis_cli.design.synthesis` -- pole placement (Sect. 3.1, 4.1) with
  every start screened on the full plant before selection.
"""
