"""Closed-loop simulation (Sect. 4): integrator, metrics, crouch-to-stand and viability maps."""
