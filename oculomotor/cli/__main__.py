"""``python -m oculomotor.cli``: the ``oculomotor`` command without its entry point.

A Ctrl-C while the command's modules are still being imported (the first half second) is
exit 130 without a traceback, as it is once :func:`oculomotor.cli.main` runs."""

import sys

try:
    from oculomotor.cli import main
except KeyboardInterrupt:
    sys.exit(130)

sys.exit(main())
