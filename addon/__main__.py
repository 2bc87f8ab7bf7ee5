"""``python -m addon ...``: the command line (see addon.cli)."""

import sys

from .cli import main

if __name__ == "__main__":  # not when a Dask worker process (spawned) imports this module
    sys.exit(main())
