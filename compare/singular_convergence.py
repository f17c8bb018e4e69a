"""``python -m compare.singular_convergence`` from the checkout: :func:`coords.compare.singular_convergence.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.singular_convergence is the checkout's command only; import coords.compare.singular_convergence")

from coords.compare.singular_convergence import main

sys.exit(main())
