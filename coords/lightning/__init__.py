"""Lightning (rational least-squares) solvers for the harmonic and biharmonic coordinates.

:mod:`coords.lightning.basis` builds the Goursat basis (Arnoldi polynomials, poles clustered at
the vertices, vertex logs), :mod:`coords.lightning.fit` fits all coordinate columns of a cage in
one least-squares problem, adaptively to a boundary-residual tolerance, and
:mod:`coords.lightning.expansion` evaluates the fit inside from Taylor expansions on boxes.
"""
