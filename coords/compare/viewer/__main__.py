"""``python -m compare.viewer``: the coordinate-function view (:mod:`coords.compare.viewer.field`)."""

import sys

from .field import cli

sys.exit(cli())
