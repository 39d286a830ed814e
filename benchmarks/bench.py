#!/usr/bin/env python3
"""Run ``slipsim bench`` from a checkout: ``python benchmarks/bench.py [--vs-lammps] ...``.

The same command as ``slipsim bench`` (see ``src/slipsim/bench/``); this script only
puts the checkout's ``src/`` first on the import path.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from slipsim.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
