"""Controllers (Sect. 3), closed-loop linearisation (Appendix 2) and the synthesis objective (Eq. 18-19)."""
