"""Reading a run afterwards: the decisions and the attempts as tables (each
attempt with its performer, outcome and cause), the tree's state and the
world's at any simulated time (rebuilt from the log alone), the run's
summary replayed from the log, a timeline of who did each task, and an
operator's learning curve from a model store
(executive/learning_curve.py, whose names are imported from here too)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from arbitration.cost import DecisionKind
from arbitration.performer import Performer
from executive.learning_curve import LearningCurve, check_operator, learning_curve, plot_learning
from executive.log import LogContents
from executive.summary import Summary
from executive.text_table import text_table
from trees.events import (
    AttemptEvent,
    DecisionEvent,
    GrantedEvent,
    HeaderEvent,
    QueuedEvent,
    RepairEvent,
    StatusEvent,
    WorldEvent,
    folded,
    placed,
)

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes

    from arbitration.cost import Prices

__all__ = [  # the learning curve's names, imported from here as before
    "LearningCurve",
    "check_operator",
    "learning_curve",
    "plot_learning",
]

STATUS_MARK = {"INVALID": "-", "RUNNING": "*", "SUCCESS": "o", "FAILURE": "x"}
STATUS_UNICODE = {"INVALID": "-", "RUNNING": "*", "SUCCESS": "✓", "FAILURE": "✕"}


def _number(value: object, digits: int = 1) -> str:
    if value is None:
        return "-"
    if isinstance(value, str):
        return value  # "inf"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if math.isfinite(value) else str(value)
    return str(value)


DECISION_COLUMNS = [  # (title, log key, least width, right-aligned)
    ("t", "t", 8, True),
    ("node", "node", 34, False),
    ("agent", "agent", 11, False),
    ("skill", "skill", 19, False),
    ("F", "failures", 2, True),
    ("j", "trials", 3, True),
    ("E(t_r)", "e_t_r", 7, True),
    ("h*", "handoff_at", 3, True),
    ("E(t_h)", "e_t_h", 7, True),
    ("predictor", "predictor", 13, False),
    ("choice", "choice", 10, False),
    ("initiator", "initiator", 9, False),
]


# The lookahead policy's terms (arbitration.lookahead), shown after the
# others when the log has lookahead decisions: (title, term, width, digits).
LOOKAHEAD_COLUMNS = [
    ("practice", "practice_value", 8, 1),
    ("info", "information_value", 6, 1),
    ("fatigue", "fatigue_factor", 7, 2),
    ("wait", "expected_wait", 6, 1),
    ("sd", "predictive_sd", 6, 1),
    ("factor", "operator_factor", 6, 2),
]


def decisions_table(log: LogContents) -> str:
    decisions = log.of(DecisionEvent)
    lookahead = any(e.decision.lookahead is not None for e in decisions)
    extra = LOOKAHEAD_COLUMNS if lookahead else []
    columns = [(title, width, right) for title, _, width, right in DECISION_COLUMNS]
    columns += [(title, width, True) for title, _, width, _ in extra]
    rows = []
    for event in decisions:
        line = event.to_json()
        terms = event.decision.lookahead or {}
        rows.append(
            [_number(line.get(key)) for _, key, _, _ in DECISION_COLUMNS]
            + [_number(terms.get(term), digits) for _, term, _, digits in extra]
        )
    return text_table(columns, rows)


ATTEMPT_COLUMNS = [  # (title, least width, right-aligned)
    ("t_start", 8, True),
    ("t_end", 8, True),
    ("node", 34, False),
    ("skill", 19, False),
    ("by", 10, False),
    ("performer", 9, False),
    ("F", 2, True),
    ("outcome", 12, False),
    ("cause", 0, False),
]


ABORTED_BY = {  # a decision that cuts an attempt short, in words
    DecisionKind.TAKEOVER: "the operator took over",
    DecisionKind.TAKE_BACK: "the system took control back",
}


def cuts(decisions: Iterable[DecisionEvent]) -> dict[tuple[str, float], str]:
    """What cut attempts short, by (node, time): the takeovers and
    take-backs among `decisions` (each at the end of the attempt it cut)."""
    return {(e.task.node, e.t): ABORTED_BY[e.decision.kind]
            for e in decisions if e.decision.kind in ABORTED_BY}  # fmt: skip


def cause_of(attempt: AttemptEvent, cut_by: Mapping[tuple[str, float], str]) -> str | None:
    """Why `attempt` did not succeed (the world's words; for an aborted
    one, the takeover or take-back in `cut_by` that cut it short), None for
    a success."""
    if attempt.outcome == "aborted":
        return cut_by.get((attempt.task.node, attempt.t_end), attempt.detail)
    return None if attempt.outcome == "success" else attempt.detail


def attempts_with_causes(log: LogContents) -> list[tuple[AttemptEvent, str | None]]:
    """Every attempt with why it did not succeed (`cause_of`)."""
    cut_by = cuts(log.of(DecisionEvent))
    return [(a, cause_of(a, cut_by)) for a in log.of(AttemptEvent)]


def attempt_json(attempt: AttemptEvent, cause: str | None) -> dict[str, object]:
    """An attempt's log line with its performer and cause."""
    return {**attempt.to_json(), "performer": attempt.performer.value, "cause": cause}


def attempts_table(log: LogContents) -> str:
    """Every attempt: when, which task, who (the operator's name or the
    system, and the performer), failures before it, outcome and cause."""

    rows = [
        [
            _number(a.t_start),
            _number(a.t_end),
            a.task.node,
            a.task.skill,
            a.by,
            a.performer.value,
            str(a.failures_before),
            a.outcome,
            cause or "",
        ]
        for a, cause in attempts_with_causes(log)
    ]
    return text_table(ATTEMPT_COLUMNS, rows)


def attempts_json(log: LogContents) -> str:
    return json.dumps([attempt_json(a, c) for a, c in attempts_with_causes(log)], indent=1)


@dataclass(frozen=True)
class QueueWait:
    """A task waited for the one operator from `t_queued` to `t_granted`
    (None: still waiting when the log ends)."""

    node: str
    agent: str
    skill: str
    t_queued: float
    t_granted: float | None
    waiting_for: str | None


def queue_waits(log: LogContents) -> list[QueueWait]:
    """Every wait for the operator, in the order the waits began."""
    open_waits: dict[str, QueuedEvent] = {}
    waits: list[tuple[QueuedEvent, float | None]] = []
    for event in log.events:
        if isinstance(event, QueuedEvent):
            open_waits[event.task.node] = event
        elif isinstance(event, GrantedEvent) and event.task.node in open_waits:
            waits.append((open_waits.pop(event.task.node), event.t))
    waits += [(q, None) for q in open_waits.values()]
    waits.sort(key=lambda w: w[0].t)
    return [
        QueueWait(q.task.node, q.task.agent, q.task.skill, q.t, granted, q.waiting_for)
        for q, granted in waits
    ]


def mission_prices(log: LogContents) -> Prices | None:
    """The mission's prices as the run had them: the header's; for a log
    written before headers carried them, its mission file's if that can
    still be read (its path is relative to where the run was started), else
    None."""
    from arbitration.cost import Prices
    from executive.run import chosen_prices
    from trees.errors import MissionError
    from trees.plan import load_plan

    recorded = _header(log).prices
    if recorded is not None:
        try:
            return Prices(**recorded)
        except (TypeError, ValueError):  # a key no price has, a price out of its bounds
            return None
    try:
        return chosen_prices(load_plan(_header(log).mission_file, need_calibration=False))
    except (MissionError, OSError, ValueError):
        return None


def replayed_summary(log: LogContents, prices: Prices | None = None) -> Summary:
    """The run's summary, as the run printed it, from its log alone."""
    summary = Summary(prices)
    for event in log.events:
        summary.callback(event)
    return summary


def state_at(log: LogContents, t: float) -> dict[str, str]:
    """Each node's status at simulated time t: the last status event at or
    before t, INVALID before any."""
    state = {node["id"]: "INVALID" for node in _header(log).tree}
    for event in log.of(StatusEvent):
        if event.t > t:
            break
        state[event.node] = event.to
    return state


def tree_text(log: LogContents, state: dict[str, str], unicode: bool = True) -> str:
    marks = STATUS_UNICODE if unicode else STATUS_MARK
    children: dict[str | None, list[dict]] = {}
    for node in _header(log).tree:
        children.setdefault(node["parent"], []).append(node)
    lines: list[str] = []

    def visit(node: dict, depth: int) -> None:
        lines.append(f"{'    ' * depth}{node['name']} [{marks[state[node['id']]]}]")
        for child in children.get(node["id"], []):
            visit(child, depth + 1)

    for root in children.get(None, []):
        visit(root, 0)
    return "\n".join(lines)


# a node's fill by its status, as the report's tree colours it
STATUS_FILL = {"INVALID": "#eeeeee", "RUNNING": "#ffd27a", "SUCCESS": "#b7e1b0",
               "FAILURE": "#f3a5a5"}  # fmt: skip


def tree_dot(log: LogContents, state: dict[str, str], t: float) -> str:
    """Graphviz dot of the run's tree at time t, each node filled by its
    status then (`executive inspect LOG --at T --format dot`)."""

    def quoted(text: str) -> str:
        escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'

    header = _header(log)
    lines = [
        "digraph mission {",
        f"  label={quoted(f'{header.mission} at t = {t:g} s')}; labelloc=t;",
        "  rankdir=LR; ordering=out; ranksep=0.3; nodesep=0.1;",
        '  node [fontname="Helvetica", fontsize=9, margin="0.05,0.02", shape=box, '
        'style="rounded,filled"];',
    ]
    world = [world_heading(log, t)]
    found = world_at(log, t)
    if found is not None:
        world += [f"{key}: {value}" for key, value in world_rows(found[1], unicode=False)]
    note = "".join(line.replace("\\", "\\\\").replace('"', '\\"') + "\\l" for line in world)
    lines.append(f'  "::world" [shape=note, style=solid, label="{note}"];')  # no node id has ::
    for node in header.tree:
        status = state[node["id"]]
        label = f"{node['name']}\n{status.lower()}"
        lines.append(f"  {quoted(node['id'])} [label={quoted(label)}, "
                     f"fillcolor={quoted(STATUS_FILL[status])}];")  # fmt: skip
        if node["parent"] is not None:
            lines.append(f"  {quoted(node['parent'])} -> {quoted(node['id'])};")
    lines.append("}")
    return "\n".join(lines) + "\n"


# -- the world's state at a time (the blackboard view) -----------------------

NO_WORLD = "not in this log (it was written before logs kept the world's state)"


def no_world_note(log: LogContents) -> str:
    """Why a log holds no world state. A log's first world event follows its
    header, so one with events after the header but none of the world's was
    written before logs kept it (NO_WORLD); one of a header alone stops
    early, cut off or still being written, before its first world state."""
    if len(log.events) > 1:
        return NO_WORLD
    return "the log stops after its header, before its first world state (cut off, or still " \
        "being written)"


def world_states(log: LogContents) -> list[tuple[float, dict[str, Any]]]:
    """Each world event's time with the world's whole state then (the
    log's events folded: each holds what changed)."""
    return list(folded(log.of(WorldEvent)))


def world_at(log: LogContents, t: float) -> tuple[float, dict[str, Any]] | None:
    """The world's state at simulated time t, with when the log took it:
    the last world event at or before t (by the rule of `state_at`), folded
    over those before it; None before the first or in a log without them."""
    found = None
    for logged, state in folded(log.of(WorldEvent)):
        if logged > t:
            break
        found = logged, state
    return found


def world_layout(log: LogContents) -> dict[str, Any] | None:
    """The scene's layout (the first world event's), None in a log without it."""
    return next((e.layout for e in log.of(WorldEvent) if e.layout is not None), None)


def _listed(items: list[str], one: str, many: str) -> str:
    if not items:
        return "none"
    return f"{one if len(items) == 1 else many} {', '.join(items)}"


def world_rows(state: dict[str, Any], unicode: bool = True) -> list[tuple[str, str]]:
    """A world state as a blackboard: the log's keys of what holds what
    (and `placed`, the beams with both ends latched), each with its value
    in words; the poses are for the drawing."""
    arrow = "→" if unicode else "->"
    by_beam: dict[int, list[str]] = {}
    for side, end, node in state["latched"]:
        by_beam.setdefault(side, []).append(f"{end} {arrow} node {node}")
    latched = "; ".join(f"beam {side} ({', '.join(ends)})" for side, ends in by_beam.items())
    acquired = [f"beam {side} {end} end (node {node})" for side, end, node in state["acquired"]]
    held, dropped = state["held"], state["dropped"]
    return [
        ("held", "nothing" if held is None else f"beam {held}"),
        ("braced", _listed([str(n) for n in state["braced"]], "node", "nodes")),
        ("placed", _listed([str(b) for b in placed(state)], "beam", "beams")),
        ("latched", latched or "none"),
        ("acquired", "; ".join(acquired) or "none"),
        ("dropped", "none" if dropped is None else f"beam {dropped}, to be recovered"),
        ("crane_stuck", "yes" if state["crane_stuck"] else "no"),
    ]


def world_heading(log: LogContents, t: float) -> str:
    """The world part's first line: the time, and when the log took the
    state (or why there is none)."""
    found = world_at(log, t)
    if found is not None:
        return f"world at t = {t:g} s (logged at t = {found[0]:g} s)"
    events = log.of(WorldEvent)
    if not events:
        return f"world at t = {t:g} s: {no_world_note(log)}"
    return f"world at t = {t:g} s: not logged yet (its first state is at t = {events[0].t:g} s)"


def world_text(log: LogContents, t: float, unicode: bool = True) -> str:
    """The world's state at t as a blackboard, under its heading."""
    lines = [world_heading(log, t)]
    found = world_at(log, t)
    if found is not None:
        rows = world_rows(found[1], unicode)
        width = max(len(key) for key, _ in rows)
        lines += [f"    {key:<{width}} : {value}" for key, value in rows]
    return "\n".join(lines)


def world_json(log: LogContents, t: float) -> dict[str, Any] | None:
    """The world's whole state at t by the log's keys, with `t` when it
    was logged and `placed`; None where `world_heading` says why there is
    none."""
    found = world_at(log, t)
    if found is None:
        return None
    logged, state = found
    return {"t": logged, **state, "placed": placed(state)}


def _header(log: LogContents) -> HeaderEvent:
    if log.header is None:
        raise ValueError(f"{log.path}: no header")
    return log.header


def decisions_json(log: LogContents) -> str:
    return json.dumps([e.to_json() for e in log.of(DecisionEvent)], indent=1)


def state_json(log: LogContents, t: float) -> str:
    """The tree's state and the world's at t (`world`: null, with
    `world_note` saying why, where the log has none then)."""
    world = world_json(log, t)
    shown: dict[str, Any] = {"t": t, "status": state_at(log, t), "world": world}
    if world is None:
        shown["world_note"] = world_heading(log, t).partition(": ")[2]
    return json.dumps(shown, indent=1)


def task_label(node: str) -> str:
    """A task's short name for a bar: the last part of its node id."""
    return node.rsplit("/", 1)[-1]


PERFORMER_COLOURS = {Performer.SYSTEM: "tab:blue", Performer.OPERATOR: "tab:orange"}
MAX_LABELLED_BARS = 400  # past this many attempts, names would be unreadable anyway


def plot_timeline(log: LogContents, path: str) -> None:
    """Who did each task when: a bar per attempt (named by its task when it
    is wide enough), one row per agent, failed attempts hatched, repairs and
    catastrophic failures marked, and under each row the waits for the
    operator."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    attempts = log.of(AttemptEvent)
    waits = queue_waits(log)
    agents = sorted({a.task.agent for a in attempts} | {w.agent for w in waits})
    row_of = {agent: i for i, agent in enumerate(agents)}
    end = max([a.t_end for a in attempts] + [0.0])
    fig, ax = plt.subplots(figsize=(14, 1.5 + 0.9 * len(agents)))
    broke = _timeline_bars(ax, log, attempts, waits, agents, row_of, end)
    ax.set_yticks(range(len(agents)), agents)
    ax.set_ylim(-0.6, len(agents) - 0.4)
    ax.invert_yaxis()
    ax.set_xlim(0, end * 1.01 or 1.0)
    ax.set_xlabel("simulated time (s)")
    header = _header(log)
    ax.set_title(
        f"{header.mission}: seed {header.seed}, policy {header.policy}, operator {header.operator}"
    )
    legend = _timeline_legend(broke)
    ax.legend(handles=legend, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _timeline_bars(
    ax: Axes,
    log: LogContents,
    attempts: list[AttemptEvent],
    waits: list[QueueWait],
    agents: list[str],
    row_of: dict[str, int],
    end: float,
) -> list[tuple[float, int]]:
    """The timeline's marks, in the order they are drawn: the attempts' bars,
    the waits for the operator, the repairs, the catastrophic failures (whose
    places it returns) and the bars' names."""
    # one broken_barh call per (agent, performer, failed): fast for long logs
    groups: dict[tuple[str, Performer, bool], list[tuple[float, float]]] = {}
    for a in attempts:
        key = (a.task.agent, a.performer, a.outcome != "success")
        groups.setdefault(key, []).append((a.t_start, a.duration))
    for (agent, performer, failed), spans in groups.items():
        ax.broken_barh(
            spans,
            (row_of[agent] - 0.3, 0.6),
            facecolors=PERFORMER_COLOURS[performer],
            edgecolor="black",
            linewidth=0.3,
            hatch="xx" if failed else None,
        )
    for agent in agents:
        spans = [
            (w.t_queued, (w.t_granted if w.t_granted is not None else end) - w.t_queued)
            for w in waits
            if w.agent == agent
        ]
        if spans:
            ax.broken_barh(spans, (row_of[agent] + 0.32, 0.12), facecolors="tab:gray")
    for agent in agents:
        mending = [(r.t_start, r.duration) for r in log.of(RepairEvent) if r.task.agent == agent]
        if mending:  # a red strip along the top of the attempt that began with it
            ax.broken_barh(mending, (row_of[agent] - 0.3, 0.14), facecolors="tab:red")
    broke = [(a.t_end, row_of[a.task.agent]) for a in attempts if a.outcome == "catastrophic"]
    if broke:
        ax.scatter(*zip(*broke, strict=True), marker="v", color="tab:red", zorder=3)
    if len(attempts) <= MAX_LABELLED_BARS:
        min_width = end / 40 if end else 0.0  # about one label's width
        for a in attempts:
            if a.duration >= min_width:
                ax.text(
                    a.t_start + a.duration / 2,
                    row_of[a.task.agent],
                    task_label(a.task.node),
                    ha="center",
                    va="center",
                    fontsize=6,
                    rotation=90 if a.duration < 2.5 * min_width else 0,
                    clip_on=True,
                )
    return broke


def _timeline_legend(broke: list[tuple[float, int]]) -> list[Artist]:
    """The timeline's legend: the performers, a failed attempt, a wait, a
    repair, and a catastrophic failure if there was one."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    legend: list[Artist] = [
        Patch(facecolor=PERFORMER_COLOURS[Performer.SYSTEM], label="system"),
        Patch(facecolor=PERFORMER_COLOURS[Performer.OPERATOR], label="operator"),
        Patch(facecolor="white", edgecolor="black", hatch="xx", label="failed attempt"),
        Patch(facecolor="tab:gray", label="waiting for the operator"),
    ]
    legend.append(Patch(facecolor="tab:red", label="repair (mending an earlier break)"))
    if broke:
        legend.append(
            plt.Line2D(
                [], [], marker="v", color="tab:red", linestyle="", label="catastrophic failure"
            )
        )
    return legend
