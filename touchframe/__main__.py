"""``python -m touchframe`` is the ``touchframe`` command."""

import sys

from touchframe.cli import main

sys.exit(main())
