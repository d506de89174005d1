"""Reports of SIL flights: time series (CSV + column doc), ``summary.json``, plots and a
one-page ``report.md``; every file is written atomically (temp file + ``os.replace``)."""

from ground_sim.report.atomic import write_atomic, write_json_atomic, write_text_atomic
from ground_sim.report.summary import THESIS, deterministic_part, summarize
from ground_sim.report.timeseries import COLUMNS, read_csv, write_csv
from ground_sim.report.writer import write_report

__all__ = [
    "COLUMNS",
    "THESIS",
    "deterministic_part",
    "read_csv",
    "summarize",
    "write_atomic",
    "write_csv",
    "write_json_atomic",
    "write_report",
    "write_text_atomic",
]
