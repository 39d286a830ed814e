"""``python -m slipsim`` runs the command-line interface."""
from slipsim.cli import console

console()
