"""MAT v4 result files in the "Dymola format" (Aclass, name, description, dataInfo, data_1, data_2).

Written as Dymola and OpenModelica do (``binTrans``): each matrix is stored column-major, so
``name`` is ``(max_len, n)`` with one name per column, ``dataInfo`` is ``(4, n)``, ``data_1``
is ``(n_1, 2)`` (parameters at start and stop time) and ``data_2`` is ``(n_2, n_time)``. The
first variable is ``Time``; ``dataInfo[:, j] = (block, ±column, 0, -1)``. Readable by
``scipy.io.loadmat``, DyMat, ModelicaRes and BuildingsPy.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["write_dymola_mat", "read_dymola_mat"]


def _char_matrix(strings: Sequence[str]) -> np.ndarray:
    """Strings as a (max_len, n) uint8 matrix, one string per column (binTrans)."""
    encoded = [s.encode("utf-8") for s in strings]
    width = max([len(e) for e in encoded] + [1])
    m = np.full((width, len(encoded)), ord(" "), dtype=np.uint8)
    for j, e in enumerate(encoded):
        m[: len(e), j] = np.frombuffer(e, dtype=np.uint8)
    return m


def _write_matrix(f, name: str, data: np.ndarray, text: bool = False) -> None:
    data = np.asarray(data)
    if data.ndim == 1:
        data = data.reshape(-1, 1)
    rows, cols = data.shape
    # type code MOPT: M=0 little endian, O=0, P: 0 double, 2 int32, 5 uint8; T: 0 numeric, 1 text
    if data.dtype == np.uint8:
        p, raw = 5, data
    elif np.issubdtype(data.dtype, np.integer):
        p, raw = 2, data.astype("<i4")
    else:
        p, raw = 0, data.astype("<f8")
    code = p * 10 + (1 if text else 0)
    encoded_name = name.encode("ascii") + b"\0"
    f.write(struct.pack("<5i", code, rows, cols, 0, len(encoded_name)))
    f.write(encoded_name)
    f.write(np.asfortranarray(raw).tobytes(order="F"))


def write_dymola_mat(
    path: str | Path,
    time: np.ndarray,
    names: Sequence[str],
    descriptions: Sequence[str],
    data: np.ndarray,
    parameters: dict[str, tuple[float, str]] | None = None,
) -> Path:
    """Write a Dymola-format MAT v4 file.

    Parameters
    ----------
    path : path-like
    time : (n_time,) array
        Time points in seconds.
    names, descriptions : sequences of str
        One per trajectory column of ``data``.
    data : (n_time, n) array
        Trajectories (stored in ``data_2``).
    parameters : dict of name to (value, description), optional
        Constants (stored in ``data_1``).
    """
    path = Path(path)
    parameters = parameters or {}
    time = np.asarray(time, dtype=float)
    all_names = ["Time", *parameters, *names]
    all_desc = ["Time in [s]", *[d for _, d in parameters.values()], *descriptions]
    info = np.zeros((4, len(all_names)), dtype=np.int32)
    info[:, 0] = (0, 1, 0, -1)
    for j in range(len(parameters)):
        info[:, 1 + j] = (1, j + 2, 0, 0)
    for j in range(len(names)):
        info[:, 1 + len(parameters) + j] = (2, j + 2, 0, -1)
    t0, t1 = (time[0], time[-1]) if len(time) else (0.0, 0.0)
    data_1 = np.zeros((1 + len(parameters), 2))
    data_1[0] = (t0, t1)
    for j, (v, _) in enumerate(parameters.values()):
        data_1[1 + j] = (v, v)
    data_2 = np.vstack([time.reshape(1, -1), np.asarray(data, dtype=float).T]) if len(names) else time.reshape(1, -1)
    aclass = ["Atrajectory", "1.1", " ", "binTrans"]
    width = max(len(a) for a in aclass)
    aclass_m = np.array([[ord(c) for c in a.ljust(width)] for a in aclass], dtype=np.uint8)
    with open(path, "wb") as f:
        _write_matrix(f, "Aclass", aclass_m, text=True)
        _write_matrix(f, "name", _char_matrix(all_names), text=True)
        _write_matrix(f, "description", _char_matrix(all_desc), text=True)
        _write_matrix(f, "dataInfo", info)
        _write_matrix(f, "data_1", data_1)
        _write_matrix(f, "data_2", data_2)
    return path


def read_dymola_mat(path: str | Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, str]]:
    """Read a Dymola-format MAT file (binTrans or binNormal) with ``scipy.io.loadmat``.

    Returns
    -------
    time : ndarray
    values : dict of name to ndarray
        Trajectories at ``time``; parameters are expanded to constant arrays.
    descriptions : dict of name to str
    """
    from scipy.io import loadmat

    mat = loadmat(str(path), chars_as_strings=False, appendmat=False)
    aclass = ["".join(row).rstrip(" \0") for row in mat["Aclass"]]
    if aclass[0] != "Atrajectory":
        raise ValueError(f"{path}: not a trajectory result (Aclass = {aclass})")
    trans = len(aclass) > 3 and aclass[3] == "binTrans"

    def strings(m: np.ndarray) -> list[str]:
        m = m.T if trans else m
        return ["".join(row).rstrip(" \0").encode("latin-1").decode("utf-8") for row in m]

    names = strings(mat["name"])
    desc = strings(mat["description"])
    info = mat["dataInfo"] if trans else mat["dataInfo"].T
    blocks = {b: (mat[f"data_{b}"].T if trans else mat[f"data_{b}"]) for b in (1, 2) if f"data_{b}" in mat}
    time = blocks[2][:, 0]
    values = {}
    for j, n in enumerate(names):
        block, col = int(info[0, j]), int(info[1, j])
        if block == 0:
            values[n] = time
            continue
        d = blocks[block]
        v = d[:, abs(col) - 1] * (1 if col > 0 else -1)
        values[n] = np.full(len(time), v[0]) if block == 1 else v
    return time, values, dict(zip(names, desc))
