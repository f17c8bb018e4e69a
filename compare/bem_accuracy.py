"""``python -m compare.bem_accuracy`` from the checkout: :func:`coords.compare.bem_accuracy.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.bem_accuracy is the checkout's command only; import coords.compare.bem_accuracy")

from coords.compare.bem_accuracy import main

sys.exit(main())
