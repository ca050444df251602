"""File formats of a stationary model: the CSV node, DOF and contact tables, Matrix Market, Abaqus and MATLAB matrix files.

Every reader takes one file and names the file and the line (or the matrix row) in its
refusals, so that other importers can use it on its own; :mod:`.matrix_checks` holds the checks
of a matrix once read (finite, symmetric, entries within range of the diagonal).
"""
