"""Input tables for masters that hold the FMU's inputs over each communication step.

The fretting FMU reaches, at the end of a step from t to t + h, the input values set
before the step. A master that sets the table's value at t and gives neither input
derivatives (FMI 2.0) nor the intermediate update (FMI 3.0), as fmpy's
``simulate_fmu(..., input=table)`` does, therefore lags the table by one step. Shifting
the table by one step removes the lag:

    from held_inputs import shift_for_held_inputs
    res = simulate_fmu("fretting.fmu", input=shift_for_held_inputs(table, 1.0),
                       output_interval=1.0, stop_time=40.0)

Copy this file next to your script; it needs numpy only.
"""
import numpy as np


def shift_for_held_inputs(table, step):
    """The structured array ``table`` (a ``time`` column, then one column per input)
    with each input's value at ``time`` replaced by its value at ``time + step``
    (linear between the table's rows, the last value after its end), so that the
    step from t to t + step ends at the table's value at t + step."""
    names = table.dtype.names
    if not names or names[0] != "time":
        raise ValueError("the table's first column must be 'time'")
    if not step > 0:
        raise ValueError(f"step = {step} must be > 0 (the master's communication step, s)")
    t = table["time"]
    if np.any(np.diff(t) < 0):
        raise ValueError("the table's times must not decrease")
    out = table.copy()
    for name in names[1:]:
        out[name] = np.interp(t + step, t, table[name])
    return out
