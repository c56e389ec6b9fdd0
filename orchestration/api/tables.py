"""The API's tables: rows of dicts as a numpy structured array, and a DataFrame on request.

The commands write CSV; a script wants typed columns without parsing them back. numpy is
a dependency already, pandas is not: ``Table.frame()`` imports pandas only when asked, so
that heli-cosim works without it.
"""
import numbers

import numpy as np


def structured(rows, columns):
    """The rows (dicts) as a structured array of ``columns``, in order. A column's dtype
    follows its values: bool, int, float or str. A value a row lacks (a failed run has no
    figures) is NaN in a float column, False in a bool one, "" in a str one."""
    dtypes = [(name, _dtype([r[name] for r in rows if name in r])) for name in columns]
    missing = {"?": False, "f8": np.nan, "i8": 0}
    records = [tuple(r.get(name, missing.get(dtype, "")) for name, dtype in dtypes)
               for r in rows]
    return np.array(records, dtype=dtypes)


def _dtype(values):
    if values and all(isinstance(v, (bool, np.bool_)) for v in values):
        return "?"
    if values and all(isinstance(v, numbers.Integral) for v in values):
        return "i8"
    if all(isinstance(v, numbers.Real) or v is None for v in values):
        return "f8"
    return f"U{max([1, *(len(str(v)) for v in values)])}"


class Table:
    """A command's table: ``table`` is a numpy structured array (``table["run"]``),
    ``frame()`` the same as a pandas DataFrame if pandas is installed."""

    def __init__(self, table):
        self.table = table

    def frame(self):
        try:
            import pandas
        except ImportError:
            from ..errors import HeliCosimError
            raise HeliCosimError("frame() needs pandas (pip install pandas); .table is "
                                 "the same as a numpy structured array") from None
        return pandas.DataFrame(self.table)
