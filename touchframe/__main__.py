"""``python -m touchframe`` is the ``touchframe`` command."""

import sys

from touchframe.commands.main import main

sys.exit(main())
