"""``python -m experiments.bem_lightning`` from the checkout: :func:`coords.experiments.bem_lightning.main`."""

import sys

if __name__ != "__main__":
    raise ImportError("experiments.bem_lightning is the checkout's command only; import coords.experiments.bem_lightning")

from coords.experiments.bem_lightning import main

sys.exit(main())
