"""``python -m compare.benchmark`` from the checkout: :func:`coords.compare.benchmark.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.benchmark is the checkout's command only; import coords.compare.benchmark")

from coords.compare.benchmark import main

sys.exit(main())
