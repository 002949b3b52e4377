"""``python -m oculomotor.cli``: the ``oculomotor`` command without its entry point."""

import sys

from oculomotor.cli import main

sys.exit(main())
