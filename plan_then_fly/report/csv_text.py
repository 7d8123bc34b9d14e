"""CSV text of a table, byte for byte as pandas writes it, built a column at a time.

``DataFrame.to_csv(index=False, float_format=..., lineterminator="\\n")`` formats every cell through
its generic writer: 0.2-0.5 s for one 12,500-row Jacksboro flight, about a tenth of the report's
time.  Float, bool, int and plain-text columns are formatted here with the same ``%`` format over
whole columns (NaN as the empty cell, as pandas' ``na_rep``); any other table (a text cell that the
csv module would quote, a mixed column, a single column, an odd column name) goes to pandas itself.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: characters that make the csv module quote a cell (delimiter, quote, line ends)
_QUOTED = (",", '"', "\n", "\r")


def _plain(values) -> bool:
    return all(type(v) is str and not any(q in v for q in _QUOTED) for v in values)


def _column(series: pd.Series, float_format: str) -> list[str] | None:
    """The cells of one column as text, or None when pandas must write this table."""
    dtype = series.dtype
    if dtype == np.float64:
        values = series.to_numpy()
        cells = [float_format % v for v in values.tolist()]
        for i in np.flatnonzero(np.isnan(values)).tolist():
            cells[i] = ""
        return cells
    if dtype == np.bool_:
        return ["True" if v else "False" for v in series.tolist()]
    if dtype == np.int64:
        return [str(v) for v in series.tolist()]
    if dtype == object or isinstance(dtype, pd.StringDtype):
        values = series.tolist()
        return values if _plain(values) else None
    return None


def csv_text(df: pd.DataFrame, float_format: str) -> str:
    """``df.to_csv(index=False, float_format=float_format, lineterminator="\\n")``, faster."""
    names = list(df.columns)
    columns = [_column(df.iloc[:, k], float_format) for k in range(len(names))] if len(names) > 1 else [None]
    if any(c is None for c in columns) or not _plain(names):
        return df.to_csv(index=False, float_format=float_format, lineterminator="\n")
    return ",".join(names) + "\n" + "".join(",".join(row) + "\n" for row in zip(*columns))
