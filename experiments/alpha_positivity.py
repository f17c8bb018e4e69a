"""``python -m experiments.alpha_positivity`` from the checkout: :func:`coords.experiments.alpha_positivity.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.alpha_positivity is the checkout's command only; import coords.experiments.alpha_positivity")

from coords.experiments.alpha_positivity import main

sys.exit(main())
