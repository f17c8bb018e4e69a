"""``python -m compare.igl_biharmonic_flags`` from the checkout: :func:`coords.compare.igl_biharmonic_flags.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.igl_biharmonic_flags is the checkout's command only; import coords.compare.igl_biharmonic_flags")

from coords.compare.igl_biharmonic_flags import main

sys.exit(main())
