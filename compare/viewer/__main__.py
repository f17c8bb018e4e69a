"""``python -m compare.viewer``: the coordinate-function view (:mod:`compare.viewer.field`)."""

import sys

from .field import cli

sys.exit(cli())
