"""``python -m experiments.reference_accuracy`` from the checkout: :func:`coords.experiments.reference_accuracy.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.reference_accuracy is the checkout's command only; import coords.experiments.reference_accuracy")

from coords.experiments.reference_accuracy import main

sys.exit(main())
