"""``python -m uvms.cli``: the ``uvms`` command line."""
import sys

from uvms.cli import main

sys.exit(main())
