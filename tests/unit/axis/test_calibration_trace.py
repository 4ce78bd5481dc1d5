"""Calibration traces (hil.calibration.trace): checked on reading, a bad one is a one-line error."""
from __future__ import annotations

import numpy as np
import pytest

from hil.calibration.trace import COLUMNS, MAX_S, TraceError, load_trace, write_trace_csv


def _trace(tmp_path, name="t.csv", n=50):
    t = np.arange(n) * 0.01
    cmd = np.full((n, 3), 70.0)
    act = cmd + 0.1
    return write_trace_csv(tmp_path / name, t, cmd, act)


def test_a_written_trace_reads_back(tmp_path):
    tr = load_trace(_trace(tmp_path))
    assert tr.t_s[0] == 0.0 and tr.cmd_mm.shape == (50, 3) and np.allclose(tr.actual_mm, 70.1)


def _edit(path, line: int, column: str, value: str):
    rows = path.read_text().splitlines()
    header = rows[0].split(",")
    cells = rows[line - 1].split(",")
    cells[header.index(column)] = value
    rows[line - 1] = ",".join(cells)
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("line, column, value, words", [
    (5, "t_s", "0.0", "time does not increase"),
    (7, "a2.actual_mm", "nan", "is not a stroke in 0..250 mm"),
    (9, "a1.stroke_cmd_mm", "260", "is not a stroke in 0..250 mm"),
    (4, "a3.actual_mm", "x", "not a number"),
])
def test_a_bad_row_names_file_line_and_column(tmp_path, line, column, value, words):
    p = _edit(_trace(tmp_path), line, column, value)
    with pytest.raises(TraceError) as e:
        load_trace(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{p}:{line}: column {column!r}") and words in msg, msg


def test_a_missing_axis_column_and_a_missing_file(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("t_s," + ",".join(c for c in COLUMNS if c != "a3.actual_mm") + "\n0," + ",".join(["70"] * 5) + "\n")
    with pytest.raises(TraceError, match=r"header: no column 'a3.actual_mm'"):
        load_trace(p)
    with pytest.raises(TraceError, match=r"no such file"):
        load_trace(tmp_path / "none.csv")


def test_a_two_hour_trace_is_refused_in_bounded_time(tmp_path):
    p = tmp_path / "long.csv"
    with open(p, "w") as f:
        f.write("t_s," + ",".join(COLUMNS) + "\n")
        for i in range(2 * 3600 * 10):             # 2 h at 10 Hz
            f.write(f"{i * 0.1!r}," + ",".join(["70"] * 6) + "\n")
    # refused on its length (bounded: at most MAX_ROWS rows are ever read)
    with pytest.raises(TraceError, match=rf"more than the {MAX_S:.0f} s a trace may be"):
        load_trace(p)
