"""study.csv, the table of a study's finished runs: one row per run (the
parameters in force, mass, seed, the figures, every measure flat and the
measures as JSON), appended one whole line per finished run, so that an
interrupted or killed study keeps what it finished and the same call resumes
it; read back at the start (a last line cut short dropped, an unreadable row
left out and its run done again)."""
from __future__ import annotations

import contextlib
import csv
import io
import json
import os
from collections.abc import Mapping
from typing import Any

from ..case import TARGETS
from ..errors import StudyError
from ..outputs import written_atomically
from .spec import Key, key_of

STUDY_CSV = "study.csv"
# Columns of study.csv: these first, then the parameters, then the figures.
KEY_COLUMNS = ["status", "filter", "scenario", "mass_kg", "seed"]
FIGURE_COLUMNS = ["effort", "transfer_time_s", "turn_ok", "misses", "failed_targets",
                  *TARGETS, "reversal_flip_directions"]
TAIL_COLUMNS = ["wall_s", "error", "measures_json"]
_SKIPPED_MEASURES = ("segments", "filter", "filter_params", "scenario", "mass_kg", "seed")


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (dict, list)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def flat_measures(measures: Mapping[str, Any]) -> dict[str, Any]:
    """run_case's measures one level flat (a caster's figure as ..._LF), without what
    the key columns hold."""
    out: dict[str, Any] = {}
    for key, value in measures.items():
        if key in _SKIPPED_MEASURES:
            continue
        if isinstance(value, dict):
            out.update({f"{key}_{k}": v for k, v in value.items()})
        else:
            out[key] = value
    return out



class StudyTable:
    """study.csv: the finished runs, read at start, appended as runs finish.

    Each row goes out as one whole line in one write(2) to a file opened
    for appending: an interrupted or killed study leaves every line it
    finished; a last line cut short (a kill during that very write) is
    dropped when the table is opened again.

    Args:
        path: study.csv.
        params: the parameter columns of this study.

    Raises:
        StudyError: a file that is no study table, or one of other parameters.
        OSError: it cannot be read or written.
    """

    def __init__(self, path: str, params: list[str]):
        self.path, self.params = path, params
        self.rows: dict[Key, dict[str, str]] = {}
        self.header: list[str] = []
        self.dropped_partial = False
        #: the rows that could not be read, each in words ("line 3: ..."): left
        #: out, so that their runs are done again
        self.unreadable: list[str] = []
        if os.path.exists(path):
            self._read()
        self.fd = -1  # opened at the first row: a study that never ran one leaves no file

    def _read(self) -> None:
        with open(self.path, "rb") as f:
            data = f.read()
        if data and not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            with open(self.path, "r+b") as f:
                f.truncate(cut)
            data, self.dropped_partial = data[:cut], True
        reader = csv.DictReader(io.StringIO(data.decode("utf-8")))
        self.header = list(reader.fieldnames or [])
        if not self.header:
            return
        missing = [c for c in (*KEY_COLUMNS, "measures_json") if c not in self.header]
        if missing:
            raise StudyError(f"{self.path} is no study table (it lacks the columns "
                             f"{', '.join(missing)}): give another --out")
        from path_filter.parameters import BY_NAME
        theirs = [c for c in self.header if c in BY_NAME]
        if sorted(theirs) != sorted(self.params):
            raise StudyError(f"{self.path} holds a study of the parameters {', '.join(theirs)}; "
                             f"this one has {', '.join(self.params)}: give another --out")
        for row in reader:
            problem = self._unreadable(row)
            if problem:
                self.unreadable.append(f"line {reader.line_num}: {problem}")
                continue
            self.rows[self.key(row)] = row

    def _unreadable(self, row: Mapping[Any, Any]) -> str | None:
        """What keeps a row as read from being one (a line cut short or run
        into another, a key that is no number, figures that are no JSON), or None."""
        if None in row:
            return f"{len(self.header) + len(row[None])} fields for the {len(self.header)} columns"
        empty = [c for c in self.header if row.get(c) is None]
        if empty:
            return f"{len(self.header) - len(empty)} fields for the {len(self.header)} columns"
        try:
            self.key(row)
        except ValueError as error:
            return f"its key columns do not read ({error})"
        if row["status"] == "ok":
            try:
                json.loads(row["measures_json"])
            except ValueError as error:
                return f"its measures_json is no JSON ({error})"
        return None

    def key(self, row: Mapping[str, str]) -> Key:
        """The key of a row as read."""
        params = {} if row["filter"] == "off" else {p: float(row[p]) for p in self.params}
        return key_of(row["scenario"], row["filter"], float(row["mass_kg"]), int(row["seed"]),
                      params)

    def done(self, key: Key) -> dict[str, str] | None:
        """The finished row of `key`, or None (also for a run that failed)."""
        row = self.rows.get(key)
        return row if row is not None and row["status"] == "ok" else None

    def append(self, values: Mapping[str, Any]) -> None:
        """Write one row (dict by column) as one line, with the header first on an empty file."""
        row = {k: _cell(v) for k, v in values.items()}
        if self.fd < 0:
            self.fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        if not self.header:
            self.header = [*KEY_COLUMNS, *self.params, *FIGURE_COLUMNS,
                           *[k for k in row if k not in (*KEY_COLUMNS, *self.params,
                                                         *FIGURE_COLUMNS, *TAIL_COLUMNS)],
                           *TAIL_COLUMNS]
            if os.fstat(self.fd).st_size == 0:
                writer.writerow(self.header)
        writer.writerow([row.get(c, "") for c in self.header])
        data = buf.getvalue().encode("utf-8")
        while data:  # a regular file takes it in one write; a short one goes on
            data = data[os.write(self.fd, data):]
        self.rows[self.key(row)] = row

    def compact(self) -> None:
        """Rewrite the table (atomically) with one row per run, the latest, in
        order, and every column any row has."""
        self.close()
        if not self.rows:
            return
        columns = list(self.header)
        for row in self.rows.values():
            columns += [k for k in row if k not in columns]
        tail = [c for c in TAIL_COLUMNS if c in columns]
        columns = [c for c in columns if c not in TAIL_COLUMNS] + tail
        order = sorted(self.rows, key=lambda k: (k[1] != "off", k[4], k[2], k[3]))
        with written_atomically(self.path) as tmp, open(tmp, "w", newline="",
                                                        encoding="utf-8") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(columns)
            for key in order:
                writer.writerow([self.rows[key].get(c, "") for c in columns])
        self.header = columns

    def close(self) -> None:
        """Close the file (the rows stay as written); again: nothing."""
        if self.fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = -1
