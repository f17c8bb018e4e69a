"""``python -m coords.compare.viewer.p2p``: :func:`coords.compare.viewer.p2p.command.cli`."""

import sys

from .command import cli

sys.exit(cli())
