from orthosis_cli.cli.app import main

main()
