"""``python -m experiments.lightning_agreement`` from the checkout: :func:`coords.experiments.lightning_agreement.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.lightning_agreement is the checkout's command only; import coords.experiments.lightning_agreement")

from coords.experiments.lightning_agreement import main

sys.exit(main())
