"""``python -m experiments`` from the checkout: :func:`coords.experiments.__main__.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments is the checkout's command only; import coords.experiments.__main__")

from coords.experiments.__main__ import main

sys.exit(main())
