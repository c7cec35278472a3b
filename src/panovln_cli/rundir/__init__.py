"""The eval run directory (DESIGN §4.2), one owner: file names and setup (``layout``), the episode
record schema (``records``), reading / merging records and opening a run for replay (``store``)."""

from .layout import (
    CONFIG_FILE,
    EPISODES_FILE,
    META_FILE,
    RANK_GLOB,
    SUMMARY_FILE,
    check_resumable,
    git_revision,
    prepare_run_dir,
    rank_file,
    record_files,
)
from .records import (
    METRIC_FIELDS,
    PLAN_FIELDS,
    REQUIRED_FIELDS,
    EpisodeRecord,
    make_record,
    parse_record,
    validate_record,
)
from .store import RunDir, ordered, read_records, record_lines, remove_rank_files, write_merged

__all__ = [
    "CONFIG_FILE", "EPISODES_FILE", "META_FILE", "METRIC_FIELDS", "PLAN_FIELDS", "RANK_GLOB", "REQUIRED_FIELDS",
    "SUMMARY_FILE", "EpisodeRecord", "RunDir", "check_resumable", "git_revision", "make_record", "ordered",
    "parse_record", "prepare_run_dir", "rank_file", "read_records", "record_files", "record_lines",
    "remove_rank_files", "validate_record", "write_merged",
]
