"""Which crouched starts could any controller within the actuators' limits stand up (``orthosis savable``).

For each balanced start of a viability grid, a direct-collocation feasibility problem asks for a
torque history within the actuator limit that brings the orthosis into the settling band without
hyperextending the knee and with the ZMP in the support region; its minimum torque effort says how
hard the start is.  The optimum is then replayed on the compiled plant (:mod:`.replay`) so that a
cell counts as savable only when an independent integrator agrees.

* :mod:`.config` -- the validated config (``configs/paper/savable.yaml``);
* :mod:`.transcription` -- the NLP, built from :class:`~orthosis_cli.model.plant.Plant` itself;
* :mod:`.replay` -- the check of a solution on the fine-step integrator;
* :mod:`.cells` -- one chunk of cells, warm-started along the chunk, and the outcome codes;
* :mod:`.store` -- the map as a file: shards and merge.
"""
