"""``python -m obscurances.viewer [SCENE] [options]``: the same as ``obscurances view``."""

import sys

from ..cli import main

sys.exit(main(["view", *sys.argv[1:]]))
