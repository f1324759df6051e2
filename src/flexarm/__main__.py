"""``python -m flexarm`` runs the command line."""

import sys

from flexarm.cli import main

sys.exit(main())
