"""``python -m gate_service.cli``: the ``gate`` command."""

import sys

from . import main

sys.exit(main())
