"""A result CSV read back: column name -> numpy array (the first column is ``time``).
Nothing here knows about FMI."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


def read_csv(path: Path) -> dict:
    """Every column of a result CSV as a float array; no rows gives empty arrays."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    data = np.array([[float(x) for x in row] for row in body]) if body else np.zeros((0, len(header)))
    return {name: data[:, i] for i, name in enumerate(header)}


