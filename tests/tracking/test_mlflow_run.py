from parkzero.tracking import Tracker, flatten, local_store


def test_flatten_nested_config():
    assert flatten({"a": {"b": 1, "c": {"d": [1, 2]}}, "e": None}) == {
        "a.b": "1",
        "a.c.d": "[1, 2]",
        "e": "None",
    }


def test_run_round_trip_and_resume(tmp_path):
    store = local_store(tmp_path / "runs")
    tracker = Tracker(store.tracking_uri, "parkzero-test", store.artifact_uri)
    run_id = tracker.start("t1")
    tracker.log_params({"mcts": {"c_puct": 1.25}})
    tracker.log_metrics({"loss": 1.0, "nan": float("nan"), "none": None}, step=1)
    artifact = tmp_path / "note.txt"
    artifact.write_text("hello")
    tracker.log_artifact(artifact, "notes")
    tracker.finish("FAILED")

    again = Tracker(store.tracking_uri, "parkzero-test", store.artifact_uri)
    assert again.resume(run_id) == run_id
    again.log_params({"mcts": {"c_puct": 1.25}, "extra": 3})  # re-logging an existing param is fine
    again.log_metrics({"loss": 0.5}, step=2)
    again.finish()
    run = again.client.get_run(run_id)
    assert run.info.status == "FINISHED"
    assert run.data.params["mcts.c_puct"] == "1.25" and run.data.params["extra"] == "3"
    assert again.metric_history("loss") == [(1, 1.0), (2, 0.5)]
    assert "nan" not in run.data.metrics
    files = [f.path for f in again.client.list_artifacts(run_id, "notes")]
    assert files == ["notes/note.txt"]
