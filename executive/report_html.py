"""`executive report`: one self-contained HTML page of a run, for a person
with any browser. The page holds its script, its styles and the run's data
inline and loads nothing: the run's summary (with the cause of a failed
mission), a timeline per agent of every attempt (performer, outcome, cause,
hand-off waits, repairs, waits for the operator), a time scrubber showing the
tree's state and the world's at that moment by the same rule as `inspect
--at` (the world as a blackboard of its state and a drawing of the scene,
both from the log's world events alone), the decisions with every input
and reason (filterable by node, skill and initiator), the attempts, and,
given a model store, the operator's learning curves.

The data is built here from the log (`report_data`); the page's script
(`report_assets/report.js`) only draws it, so what the page shows is what
`inspect` computes. The page's markup is a Jinja2 template
(`report_assets/report.html.j2`) rendered with autoescape on, so every value
from the log is text by default."""

from __future__ import annotations

import functools
import json
from importlib import resources
from typing import TYPE_CHECKING, Any

import jinja2
from markupsafe import Markup

from executive import inspection
from executive.log import LogContents
from trees.events import (
    DecisionEvent,
    RepairEvent,
    StatusEvent,
    WorldEvent,
    folded,
    placed,
    plain,
)

if TYPE_CHECKING:
    from arbitration.cost import Prices
    from arbitration.store import ModelStore

STATUS_NAMES = ["INVALID", "RUNNING", "SUCCESS", "FAILURE"]

# (log key, title, css class) of the page's tables
DECISION_COLUMNS = [
    ("t", "t", "num"),
    ("node", "node", ""),
    ("skill", "skill", ""),
    ("kind", "kind", ""),
    ("choice", "choice", ""),
    ("initiator", "initiator", ""),
    ("failures", "F", "num"),
    ("trials", "j", "num"),
    ("e_t_r", "E(t_r)", "num"),
    ("handoff_at", "h*", "num"),
    ("e_t_h", "E(t_h)", "num"),
    ("predictor", "predictor", ""),
    ("reason", "reason", "wrap"),
]
ATTEMPT_COLUMNS = [
    ("t_start", "t_start", "num"),
    ("t_end", "t_end", "num"),
    ("node", "node", ""),
    ("skill", "skill", ""),
    ("by", "by", ""),
    ("performer", "performer", ""),
    ("failures_before", "F", "num"),
    ("outcome", "outcome", ""),
    ("cause", "cause", "wrap"),
]


def report_data(
    log: LogContents, store: ModelStore | None = None, prices: Prices | None = None
) -> dict[str, Any]:
    """Everything the page shows, as JSON-able values."""
    header = log.header
    if header is None:
        raise ValueError(f"{log.path}: no header")
    summary = inspection.replayed_summary(log, prices)
    status_nodes = [node["id"] for node in header.tree]
    index = {node: i for i, node in enumerate(status_nodes)}
    times: list[float] = []
    nodes: list[int] = []
    to: list[int] = []
    for event in log.of(StatusEvent):
        if event.node not in index:  # not in the header's tree: kept, never shown
            index[event.node] = len(status_nodes)
            status_nodes.append(event.node)
        times.append(event.t)
        nodes.append(index[event.node])
        to.append(STATUS_NAMES.index(event.to))
    attempts = []
    for i, (attempt, cause) in enumerate(inspection.attempts_with_causes(log)):
        row = inspection.attempt_json(attempt, cause)
        row.update(index=i, label=inspection.task_label(attempt.task.node))
        attempts.append(row)
    events = log.of(DecisionEvent)
    decisions = [{**e.to_json(), "index": i} for i, e in enumerate(events)]
    # the lookahead's terms as columns of their own, as `inspect` shows them
    lookahead = any(e.decision.lookahead is not None for e in events)
    extra = inspection.LOOKAHEAD_COLUMNS if lookahead else []
    for d, e in zip(decisions, events, strict=True):
        terms = e.decision.lookahead or {}
        d.update({title: terms.get(term) for title, term, _, _ in extra})
    waits = [vars(w) for w in inspection.queue_waits(log)]
    repairs = [r.to_json() for r in log.of(RepairEvent)]
    curves: list[dict[str, Any]] = []
    if store is not None:
        inspection.check_operator(store, header.operator)
        for agent, skill in store.skills():
            curve = inspection.learning_curve(store, header.operator, agent, skill)
            if curve.times:
                curves.append({**curve.to_json(), "fit_note": curve.fit_note})
    return {
        "world": world_data(log),
        "header": {
            k: getattr(header, k)
            for k in ("mission", "mission_file", "seed", "policy", "operator", "run_id")
        },
        "summary": summary.text(),
        "cause": summary.cause,
        "end_status": summary.status,
        "damage": log.damage,
        "sim_time": summary.sim_time,
        "nodes": [
            {k: node[k] for k in ("id", "parent", "kind", "name")} for node in header.tree
        ],
        "status_names": STATUS_NAMES,
        "status_nodes": status_nodes,
        "status_events": {"t": times, "node": nodes, "to": to},
        "agents": sorted({a["agent"] for a in attempts} | {w["agent"] for w in waits}),
        "attempts": attempts,
        "waits": waits,
        "repairs": repairs,
        "decisions": decisions,
        "decision_columns": [
            *DECISION_COLUMNS[:-1],
            *((title, title, "num", digits) for title, _, _, digits in extra),
            DECISION_COLUMNS[-1],
        ],
        "attempt_columns": ATTEMPT_COLUMNS,
        "curves": curves,
        "store": store.path if store is not None else None,
    }


def world_data(log: LogContents) -> dict[str, Any]:
    """The world's states for the scrubber: the scene's layout, and of each
    world event its time, what it changed (the page folds them, as the log
    is read), the placed beams then and its blackboard rows as `inspect
    --at` words them (each distinct value once, in `words`); or none, with
    the note `inspect` prints."""
    events = log.of(WorldEvent)
    layout = inspection.world_layout(log)
    if not events or layout is None:
        return {"note": inspection.no_world_note(log), "layout": None, "keys": [], "words": [],
                "states": []}  # fmt: skip
    keys: list[str] = []
    words: dict[str, int] = {}
    states = []
    for event, (t, state) in zip(events, folded(events), strict=True):
        rows = inspection.world_rows(state)
        keys = keys or [key for key, _ in rows]
        shown = [words.setdefault(value, len(words)) for _, value in rows]
        states.append(
            {"t": t, "changed": plain(event.state), "placed": placed(state), "rows": shown}
        )
    return {"note": None, "layout": layout, "keys": keys, "words": list(words), "states": states}


def _asset(name: str) -> str:
    return resources.files("executive").joinpath("report_assets", name).read_text("utf-8")


@functools.cache
def _template() -> jinja2.Template:
    """The page's template (report_assets/report.html.j2), autoescaped: a
    value is text unless it is Markup."""
    environment = jinja2.Environment(
        loader=jinja2.PackageLoader("executive", "report_assets"),
        autoescape=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )
    return environment.get_template("report.html.j2")


def _script_json(data: dict[str, Any]) -> str:
    """JSON that can sit inside a <script> element and stays JSON: every `<`
    (only ever inside a string) as its escape `\\u003c`, so no `</script`
    ends the element and no `<!--` opens the script data's escaped state.
    (`<\\!--` did the first but is no JSON escape: JSON.parse failed and
    the page stayed blank.)"""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False, ensure_ascii=False)
    return text.replace("<", "\\u003c")


def render_report(data: dict[str, Any]) -> str:
    """The page: static structure from the template, drawn by the inline
    script. Only the page's own script and styles and the run's data (as
    `_script_json` makes it safe inside a <script>) go in unescaped."""
    step = 0.1
    return _template().render(
        data=data,
        attempt_columns=ATTEMPT_COLUMNS,
        step=step,
        scrub_max=max(round(data["sim_time"] + step, 1), step),
        css=Markup(_asset("report.css")),
        script=Markup(_asset("report.js")),
        run_data=Markup(_script_json(data)),
    )


def write_report(
    log: LogContents, path: str, store: ModelStore | None = None, prices: Prices | None = None
) -> int:
    """Write the page of `log` to `path`; returns its size in bytes. Raises
    ValueError if the file cannot be written."""
    from executive.outputs import write_text

    return write_text(path, render_report(report_data(log, store, prices)), "report")
