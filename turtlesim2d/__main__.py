"""``python -m turtlesim2d``: the same as the ``turtlesim2d`` command."""

import sys

from turtlesim2d.cli import main

if __name__ == "__main__":
    sys.exit(main())
