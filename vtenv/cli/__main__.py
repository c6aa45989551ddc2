"""``python -m vtenv.cli``: the ``vtenv`` command."""

import sys

from vtenv.cli import main

sys.exit(main())
