"""Identification of the model from measured data (Sect. 2.3-2.6) and its assembly (Eq. 11)."""
