"""``python -m drillstring.cli``: the same as the ``drillstring`` command."""

import sys

from drillstring.cli.main import main

sys.exit(main())
