"""The workflow's console (snakemake_logger_plugin_sph, profiles/default): the run jobs
shown as one rule, and progress lines when the output is not a terminal."""

import logging
import re
import shutil
from pathlib import Path

import pytest
from snakemake_interface_logger_plugins.common import LogEvent
from workflow_helpers import ROOT, SNAKEFILE, SNAKEMAKE

from snakemake_logger_plugin_sph import RUN_JOBS_SHOWN, ProgressLines, shown


def record(**extra) -> logging.LogRecord:
    rec = logging.LogRecord("snakemake", logging.INFO, __file__, 1, "msg", None, None)
    rec.__dict__.update(extra)
    return rec


def test_the_run_jobs_are_shown_as_one_rule_and_the_record_is_left_alone():
    job = record(event=LogEvent.JOB_INFO, rule_name="runs_paper_1d_2")
    assert shown(job).rule_name == RUN_JOBS_SHOWN and job.rule_name == "runs_paper_1d_2"
    assert shown(record(rule_name="run_cube_3d_1")).rule_name == RUN_JOBS_SHOWN
    other = record(rule_name="study_table")
    assert shown(other) is other
    stats = {"runs_a_1": 1, "runs_a_2": 1, "run_b_1": 1, "study_table": 2, "total": 5}
    merged = shown(record(event=LogEvent.RUN_INFO, stats=stats)).stats
    assert merged == {RUN_JOBS_SHOWN: 3, "study_table": 2, "total": 5}


def test_a_line_per_five_percent_and_one_every_thirty_seconds():
    now = [0.0]
    lines: list[str] = []
    progress = ProgressLines(lines.append, clock=lambda: now[0])
    for done in range(1, 41):  # 40 jobs: a line every 2 jobs (5 %)
        now[0] += 0.1
        progress.update(done, 40)
    progress.close()
    counts = [int(re.search(r"(\d+) of 40", line).group(1)) for line in lines]
    assert counts == list(range(2, 41, 2)) and "(100 %)" in lines[-1]
    lines.clear()
    progress = ProgressLines(lines.append, clock=lambda: now[0])
    progress.update(1, 1000)  # 0.1 %: no line
    progress.close()
    assert lines == []
    now[0] += 29.0
    progress.tick()
    assert lines == []
    now[0] += 1.5
    progress.tick()  # 30 s without a line while jobs are left
    assert len(lines) == 1 and "1 of 1000 jobs done (0 %), 0:30 elapsed" in lines[0]


@pytest.mark.workflow
def test_a_build_sent_to_a_file_prints_progress_lines(tmp_path):
    import subprocess

    (tmp_path / "config").mkdir()
    shutil.copy(Path(__file__).with_name("workflow_config.yaml"), tmp_path / "config/config.yaml")
    with open(tmp_path / "out.txt", "w") as out:  # not a terminal
        subprocess.run(
            [
                SNAKEMAKE,
                "-s",
                str(SNAKEFILE),
                "-d",
                str(tmp_path),
                "-c2",
                "--workflow-profile",
                str(ROOT / "profiles" / "default"),
                "results/tables/heat.csv",
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
            check=True,
            timeout=600,
        )
    text = (tmp_path / "out.txt").read_text()
    done = re.findall(r"\] (\d+) of (\d+) jobs done \((\d+) %\)", text)
    assert done and done[-1][0] == done[-1][1] and done[-1][2] == "100", text[-2000:]
