"""MATLAB ``.mat`` files: the reader of one matrix variable (through :func:`scipy.io.loadmat`).

MATLAB v4, v6 and v7 files are read (v7.3 is HDF5 and refused with the way to save v7); the
variable is a real 2-D sparse or dense array. Refusals name the file and, where there is a choice,
list the variables the file holds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sps

from ...errors import ParameterError, nearest

__all__ = ["read_mat_matrix"]


def read_mat_matrix(path, variable: str | None = None) -> sps.csr_matrix:
    """The matrix *variable* of the MATLAB file *path*, as a CSR float64 matrix (values unchanged).

    Parameters
    ----------
    path : path
        The ``.mat`` file.
    variable : str, optional
        The variable to read; by default the only 2-D array (sparse or dense) of the file, refused
        with the list of variables when there are several or none.

    Returns
    -------
    scipy.sparse.csr_matrix
        In the file's units; a dense array is stored sparse.
    """
    path = Path(path)
    try:
        data = scipy.io.loadmat(path)
    except NotImplementedError:  # v7.3 files are HDF5
        raise ParameterError(f"{path.name}: a MATLAB v7.3 (HDF5) file; save it with save(..., '-v7') (or -v6)") from None
    except Exception as exc:  # noqa: BLE001  (scipy raises ValueError, TypeError, OSError, ... on a bad file)
        raise ParameterError(f"{path.name}: cannot read the MATLAB file ({type(exc).__name__}: {exc})") from None
    found = [k for k in data if not k.startswith("__")]
    if variable is None:
        mats = [k for k in found if sps.issparse(data[k]) or getattr(data[k], "ndim", 0) == 2]
        if len(mats) != 1:
            what = f"{len(mats)} matrices {mats}" if mats else f"no matrix (variables: {found})"
            raise ParameterError(f"{path.name}: {what}; name the one to use with variable = '...'")
        variable = mats[0]
    elif variable not in data:
        raise ParameterError(f"{path.name}: no variable '{variable}'{nearest(variable, found)}; the file holds {found}")
    A = data[variable]
    if not (sps.issparse(A) or isinstance(A, np.ndarray)) or A.ndim != 2:
        raise ParameterError(f"{path.name}: variable '{variable}' is not a 2-D numeric array ({type(A).__name__})")
    if np.iscomplexobj(A):
        raise ParameterError(f"{path.name}: variable '{variable}' is complex; give a real matrix (a complex factor goes "
                             "into the coefficient, e.g. '1j * eta')")
    if A.dtype == bool or not np.issubdtype(A.dtype, np.number):
        raise ParameterError(f"{path.name}: variable '{variable}' is not numeric (dtype {A.dtype})")
    return sps.csr_matrix(A, dtype=float)
