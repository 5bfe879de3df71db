"""The tool version (one place, imported by the artefacts' provenance and ``--version``)."""

__version__ = "0.1.0"
