"""A value as JSON takes it: NaN and infinities as null (JSON has no NaN), numpy's scalars
and arrays as Python's, tuples as lists, keys as text. For every file of ours that holds
figures (a tuning's journal and summary, the report's page)."""
import math


def jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):                   # numpy's scalars and arrays
        return jsonable(value.tolist())
    return value
