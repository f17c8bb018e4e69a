"""``python -m experiments.alpha_positivity`` from the checkout: :func:`coords.experiments.alpha_positivity.main`."""

import sys

# a dask worker started by multiprocessing's spawn re-imports the main module as __mp_main__:
# nothing to run there
if __name__ not in ("__main__", "__mp_main__"):
    raise ImportError("experiments.alpha_positivity is the checkout's command only; import coords.experiments.alpha_positivity")

if __name__ == "__main__":
    from coords.experiments.alpha_positivity import main

    sys.exit(main())
