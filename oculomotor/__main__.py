"""``python -m oculomotor``: the ``oculomotor`` command, for an environment whose scripts
folder is not on the path (the same as ``python -m oculomotor.cli``)."""

import sys

try:
    from oculomotor.cli import main
except KeyboardInterrupt:  # a Ctrl-C while the command's modules are imported
    sys.exit(130)

sys.exit(main())
