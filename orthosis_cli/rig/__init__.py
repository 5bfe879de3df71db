"""The virtual rig (Sect. 2, 5): a simulated orthosis behind a CAN protocol, and the host that drives it."""
