"""``python -m experiments.singular_convergence`` from the checkout: :func:`coords.experiments.singular_convergence.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.singular_convergence is the checkout's command only; import coords.experiments.singular_convergence")

from coords.experiments.singular_convergence import main

sys.exit(main())
