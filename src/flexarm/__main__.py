"""``python -m flexarm`` runs the command line."""

from flexarm.cli import run

run()
