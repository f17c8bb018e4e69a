"""``python -m compare.viewer`` from the checkout: :func:`coords.compare.viewer.field.cli`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.viewer is the checkout's command only; import coords.compare.viewer.field")

from coords.compare.viewer.field import cli

sys.exit(cli())
