"""``python -m orthosis_cli``: the ``orthosis`` command."""

from orthosis_cli.cli.app import main

main()
