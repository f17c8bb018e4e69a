"""``python -m experiments.igl_biharmonic_flags`` from the checkout: :func:`coords.experiments.igl_biharmonic_flags.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.igl_biharmonic_flags is the checkout's command only; import coords.experiments.igl_biharmonic_flags")

from coords.experiments.igl_biharmonic_flags import main

sys.exit(main())
