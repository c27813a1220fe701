"""``python -m cdadt`` is the ``cdadt`` command."""

import sys

from cdadt.cli import main

sys.exit(main())
