"""pyvista viewers: one coordinate function on a cage, and a point-to-point drag.

::

    python -m compare.viewer --cage l_shape --scheme biharmonic_bem --vertex 3 --deform
    python -m compare.viewer.p2p --cage rectangle --method thickness

Modules:

* :mod:`coords.compare.viewer.scene` -- pyvista meshes, outlines, textures and colour maps built from
  arrays (shared by both views);
* :mod:`coords.compare.viewer.widgets` -- the window's sliders, check boxes and sphere widgets and
  their callbacks;
* :mod:`coords.compare.viewer.cli` -- the shared command line: cage, size, screenshot options, the
  display check and one-line ``error:`` messages with exit status 2;
* :mod:`coords.compare.viewer.field` -- the coordinate-function view (``python -m compare.viewer``);
* :mod:`coords.compare.viewer.p2p` -- the point-to-point view (``python -m compare.viewer.p2p``).

Nothing is imported here, so that ``python -m compare.viewer.p2p`` runs its module once.
"""
