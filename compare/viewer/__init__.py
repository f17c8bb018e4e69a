"""The checkout's ``python -m compare.viewer`` and ``python -m compare.viewer.p2p`` (the code
is :mod:`coords.compare.viewer`)."""
