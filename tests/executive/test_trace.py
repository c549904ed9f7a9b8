"""`executive report LOG --format trace`: the run as a Chrome trace (the
Trace Event Format chrome://tracing and Perfetto read), from the log alone."""

from __future__ import annotations

import json

import pytest

from tests.executive.test_cli import SQUARE, executive


@pytest.fixture(scope="module")
def traced(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trace")
    log, trace = folder / "run.jsonl", folder / "run.json"
    assert executive("run", SQUARE, "--log", log).returncode == 0
    made = executive("report", log, "--format", "trace", "-o", trace)
    assert made.returncode == 0, made.stderr
    assert "trace of" in made.stdout and str(trace) in made.stdout
    return log, json.loads(trace.read_text())


def test_every_attempt_is_a_complete_event_on_its_agents_thread(traced):
    log, trace = traced
    events = [json.loads(line) for line in log.read_text().splitlines()]
    attempts = [e for e in events if e["event"] == "attempt"]
    threads = {e["tid"]: e["args"]["name"] for e in trace["traceEvents"]
               if e["ph"] == "M" and e["name"] == "thread_name"}  # fmt: skip
    complete = [e for e in trace["traceEvents"] if e["ph"] == "X" and e["name"] != "repair"]
    assert len(complete) == len(attempts)
    for a, x in zip(attempts, complete, strict=True):
        assert x["name"] == a["skill"] and x["cat"] == a["outcome"]
        assert x["ts"] == pytest.approx(a["t_start"] * 1e6)
        assert x["dur"] == pytest.approx((a["t_end"] - a["t_start"]) * 1e6)
        assert threads[x["tid"]] == a["agent"] and x["args"]["node"] == a["node"]
    assert set(threads.values()) == {a["agent"] for a in attempts}


def test_decisions_and_repairs_are_there_and_the_file_is_the_formats(traced):
    log, trace = traced
    events = [json.loads(line) for line in log.read_text().splitlines()]
    decisions = [e for e in events if e["event"] == "decision"]
    instants = [e for e in trace["traceEvents"] if e["ph"] == "i"]
    assert [i["ts"] for i in instants] == pytest.approx([d["t"] * 1e6 for d in decisions])
    assert all(i["cat"] == "decision" and i["s"] == "t" for i in instants)
    repairs = [e for e in events if e["event"] == "repair"]
    assert len([e for e in trace["traceEvents"] if e["name"] == "repair"]) == len(repairs)
    assert trace["displayTimeUnit"] == "ms" and trace["otherData"]["time"] == "simulated"
    for e in trace["traceEvents"]:
        assert e["ph"] in ("M", "X", "i") and isinstance(e["pid"], int)
        assert e["ph"] == "M" or (e["ts"] >= 0 and e.get("dur", 0) >= 0)


def test_a_trace_takes_no_store_and_writes_over_no_page(traced, tmp_path):
    log, _ = traced
    refused = executive("report", log, "--format", "trace", "--store", tmp_path / "s.db",
                        "-o", tmp_path / "t.json")  # fmt: skip
    assert refused.returncode == 2 and "a trace has none" in refused.stderr
    page = tmp_path / "page.html"
    assert executive("report", log, "-o", page).returncode == 0
    over = executive("report", log, "--format", "trace", "-o", page)
    assert over.returncode == 2 and page.read_text().startswith("<!")
