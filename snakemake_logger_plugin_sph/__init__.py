"""The workflow's console (``logger: sph`` in profiles/default): Snakemake's rich logger,
with two changes.

* The run jobs (one rule each, ``runs_<study>_<k>`` and ``run_<study>_<k>``,
  rules/runs.smk) are shown as one rule, ``runs``, so the progress panel has a bar per
  kind of job rather than one per chunk. Errors and Snakemake's own log file keep each
  job's rule name.
* When the console is not a terminal (output sent to a file or a pipe), where the rich
  progress panel draws nothing, a plain line ``[12:00:00] 120 of 799 jobs done (15 %),
  1:02 elapsed`` is printed whenever another 5 % of the jobs are done, and at least
  every 30 s while jobs run.
"""

from __future__ import annotations

import copy
import re
import threading
import time
from logging import LogRecord

from snakemake_interface_logger_plugins.common import LogEvent
from snakemake_logger_plugin_rich import LogHandler as RichLogHandler

RUN_JOB = re.compile(r"^runs?_\w+_\d+$")  # the rules of rules/runs.smk's run jobs
RUN_JOBS_SHOWN = "runs"
STEP = 0.05  # a progress line per 5 % of the jobs
QUIET_S = 30.0  # and at least one every 30 s


def shown(record: LogRecord) -> LogRecord:
    """``record`` as the console shows it: the run jobs' rules as one (a copy when changed)."""
    name = getattr(record, "rule_name", None)
    stats = getattr(record, "stats", None)
    if isinstance(name, str) and RUN_JOB.match(name):
        record = copy.copy(record)
        record.rule_name = RUN_JOBS_SHOWN
    elif isinstance(stats, dict) and any(RUN_JOB.match(str(k)) for k in stats):
        merged: dict = {}
        for rule, count in stats.items():
            key = RUN_JOBS_SHOWN if RUN_JOB.match(str(rule)) else rule
            merged[key] = merged.get(key, 0) + count
        record = copy.copy(record)
        record.stats = merged
    return record


class ProgressLines:
    """Plain progress lines for a console that is not a terminal."""

    def __init__(self, write, clock=time.monotonic, step: float = STEP, quiet_s: float = QUIET_S):
        self.write, self.clock, self.step, self.quiet_s = write, clock, step, quiet_s
        self.started = self.last_line = clock()
        self.done, self.total, self.shown_fraction = 0, 0, 0.0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def update(self, done: int, total: int) -> None:
        """A job finished: a line if another ``step`` of the jobs is done (or the last)."""
        with self._lock:
            self.done, self.total = done, total
            fraction = done / total if total else 1.0
            if fraction - self.shown_fraction >= self.step - 1e-12 or done == total:
                self._line()
                self.shown_fraction = fraction
        if self._thread is None and done < total:
            self._thread = threading.Thread(target=self._watch, daemon=True)
            self._thread.start()

    def tick(self) -> None:
        """A line if none was printed for ``quiet_s`` while jobs are left."""
        with self._lock:
            if (
                self.total
                and self.done < self.total
                and self.clock() - self.last_line >= self.quiet_s
            ):
                self._line()

    def _line(self) -> None:
        elapsed = int(self.clock() - self.started)
        percent = 100 * self.done / self.total if self.total else 100.0
        self.write(
            f"[{time.strftime('%H:%M:%S')}] {self.done} of {self.total} jobs done "
            f"({percent:.0f} %), {elapsed // 60}:{elapsed % 60:02d} elapsed"
        )
        self.last_line = self.clock()

    def _watch(self) -> None:
        while not self._stop.wait(1.0):
            self.tick()

    def close(self) -> None:
        self._stop.set()


class LogHandler(RichLogHandler):
    def __post_init__(self) -> None:
        super().__post_init__()
        self.lines = None
        if not self.console.is_terminal and not self.common_settings.dryrun:
            self.lines = ProgressLines(lambda text: self.console.print(text, highlight=False))

    def emit(self, record: LogRecord) -> None:
        super().emit(shown(record))
        if self.lines is not None and getattr(record, "event", None) == LogEvent.PROGRESS:
            self.lines.update(int(getattr(record, "done", 0)), int(getattr(record, "total", 0)))

    def close(self) -> None:
        if self.lines is not None:
            self.lines.close()
        super().close()
