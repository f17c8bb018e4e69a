"""``python -m experiments.bem_accuracy`` from the checkout: :func:`coords.experiments.bem_accuracy.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.bem_accuracy is the checkout's command only; import coords.experiments.bem_accuracy")

from coords.experiments.bem_accuracy import main

sys.exit(main())
