"""``python -m sb3_ar4e``: train, evaluate and plot (see ``python -m sb3_ar4e --help``)."""

import sys

from sb3_ar4e.experiments.cli import main

if __name__ == "__main__":
    sys.exit(main())
