"""``python -m hydrotools`` runs the CLI."""

from hydrotools.cli import main

main()
