"""``python -m teleosand``: the same command line as the ``teleosand`` script."""

import sys

from .cli import main

sys.exit(main())
