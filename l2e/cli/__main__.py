"""`python -m l2e.cli`: what `l2e launch` starts its children with."""

import sys

from l2e.cli import main

sys.exit(main())
