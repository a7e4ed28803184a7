#!/usr/bin/env python3
"""TRFCS re-entry simulator: command line from the checkout (the code is sim_core/cli.py, which the
installed console script `trfcs-sim` runs too)."""

import sys

from sim_core.cli import main

if __name__ == "__main__":
    sys.exit(main())
