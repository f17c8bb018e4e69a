"""``python -m compare.reference_accuracy`` from the checkout: :func:`coords.compare.reference_accuracy.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.reference_accuracy is the checkout's command only; import coords.compare.reference_accuracy")

from coords.compare.reference_accuracy import main

sys.exit(main())
