"""``python -m uvms``: the ``uvms`` command line."""
import sys

from uvms.cli import main

sys.exit(main())
