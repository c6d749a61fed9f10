"""`python -m meshcheck` runs the command line."""

from meshcheck.cli import run

run()
