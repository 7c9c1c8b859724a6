"""`python -m tofmap ...`: the same as the `tofmap` console command (see `tofmap.cli`)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
