"""``python -m auvopt``: the command line."""

from auvopt.cli import run

run()
