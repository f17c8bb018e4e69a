"""``python -m compare.lightning_agreement`` from the checkout: :func:`coords.compare.lightning_agreement.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("compare.lightning_agreement is the checkout's command only; import coords.compare.lightning_agreement")

from coords.compare.lightning_agreement import main

sys.exit(main())
