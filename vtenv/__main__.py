"""``python -m vtenv``: the ``vtenv`` command."""

import sys

from vtenv.cli import main

sys.exit(main())
