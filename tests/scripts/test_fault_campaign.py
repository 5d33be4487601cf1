"""scripts/fault_campaign.py, small: a worker kill, a kill -9 during a shard write, a corrupted
newest checkpoint and a truncated shard, one resume; nothing the store held is lost."""

import pytest

pytestmark = pytest.mark.ray


@pytest.mark.timeout(900)
def test_the_small_campaign_loses_nothing_and_keeps_one_run(tmp_path, fc):
    report = fc.run_campaign(tmp_path / "fc", kills=1, small=True, seed=0, max_minutes=12)
    assert report["completed"], report.get("error")
    totals = report["totals"]
    assert totals["kills_survived"] == totals["kills"] == 1
    assert totals["rows_lost"] == 0 and totals["unreadable_files"] == []
    assert totals["mlflow_runs"] == 1 and totals["mlflow_run_id_kept"]
    assert totals["mlflow_status"] == "FINISHED"
    (kill,) = report["kills"]
    assert kill["after_next_session"]["shards_lost_or_rewritten"] == 0
    assert kill["after_next_session"]["new_rows"] > 0  # the resumed run went on producing
    # The kill went in the moment a shard's temp file appeared. Whether the writer was still
    # before its rename (a "hit") is reported, not asserted: it is a race of milliseconds, won 5
    # times in 5 here; when it is won, the writer's temp file is still there after the kill.
    assert kill["temp_file"] is not None and kill["temp_file"].startswith(".tmp-shard-")
    if kill["hit"]:
        assert kill["at_kill"]["temp_files_left"] >= 1
    fallback = kill["checkpoint_fallback"]
    assert fallback["said"] and fallback["resumed_at_step"] == fallback["expected_step"]
    assert kill["shard_skipped_and_said"]
    assert kill["worker_kill"]["run_went_on"] and kill["worker_kill"]["restarted_as"]
    assert "| 1 | shard_write at " in fc.table(report)
