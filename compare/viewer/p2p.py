"""``python -m compare.viewer.p2p`` from the checkout: :func:`coords.compare.viewer.p2p.cli`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.viewer.p2p is the checkout's command only; import coords.compare.viewer.p2p")

from coords.compare.viewer.p2p import cli

sys.exit(cli())
