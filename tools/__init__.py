"""Scripts of the checkout that are not part of the installed package (pyproject.toml includes
only ``coords*``): ``python tools/make_shapes.py`` regenerates the packaged SVG shapes."""
