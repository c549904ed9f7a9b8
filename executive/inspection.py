"""Reading a run afterwards: the decisions as a table, the tree's state at
any simulated time (rebuilt from the log alone), a timeline of who did each
task, and an operator's learning curve from a model store."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING

from arbitration.performer import Performer
from executive.log import LogContents
from trees.events import AttemptEvent, DecisionEvent, HeaderEvent, StatusEvent

if TYPE_CHECKING:
    from arbitration.store import ModelStore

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


DECISION_COLUMNS = [
    ("t", "t", 8),
    ("node", "node", 34),
    ("agent", "agent", 11),
    ("skill", "skill", 19),
    ("F", "failures", 2),
    ("j", "trials", 3),
    ("E(t_r)", "e_t_r", 7),
    ("h*", "handoff_at", 3),
    ("E(t_h)", "e_t_h", 7),
    ("predictor", "predictor", 13),
    ("choice", "choice", 10),
    ("initiator", "initiator", 9),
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
    rows = [
        " ".join(
            [
                f"{title:>{w}}" if i in (0, 4, 5, 6, 7, 8) else f"{title:<{w}}"
                for i, (title, _, w) in enumerate(DECISION_COLUMNS)
            ]
            + [f"{title:>{w}}" for title, _, w, _ in extra]
        ).rstrip()
    ]
    for event in decisions:
        line = event.to_json()
        cells = []
        for i, (_, key, width) in enumerate(DECISION_COLUMNS):
            text = _number(line.get(key))
            cells.append(f"{text:>{width}}" if i in (0, 4, 5, 6, 7, 8) else f"{text:<{width}}")
        terms = event.decision.lookahead or {}
        for _, term, width, digits in extra:
            cells.append(f"{_number(terms.get(term), digits):>{width}}")
        rows.append(" ".join(cells).rstrip())
    return "\n".join(rows)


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


def _header(log: LogContents) -> HeaderEvent:
    if log.header is None:
        raise ValueError(f"{log.path}: no header")
    return log.header


def decisions_json(log: LogContents) -> str:
    return json.dumps([e.to_json() for e in log.of(DecisionEvent)], indent=1)


def state_json(log: LogContents, t: float) -> str:
    return json.dumps({"t": t, "status": state_at(log, t)}, indent=1)


def plot_timeline(log: LogContents, path: str) -> None:
    """Who did each task when: a bar per attempt, one row per agent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    attempts = log.of(AttemptEvent)
    agents = sorted({a.task.agent for a in attempts})
    colours = {Performer.SYSTEM: "tab:blue", Performer.OPERATOR: "tab:orange"}
    fig, ax = plt.subplots(figsize=(12, 1 + 0.8 * len(agents)))
    for a in attempts:
        row = agents.index(a.task.agent)
        hatch = None if a.outcome == "success" else "xx"
        ax.barh(
            row,
            a.duration,
            left=a.t_start,
            color=colours[a.performer],
            edgecolor="black",
            linewidth=0.3,
            hatch=hatch,
        )
    ax.set_yticks(range(len(agents)), agents)
    ax.set_xlabel("simulated time (s)")
    header = _header(log)
    ax.set_title(
        f"{header.mission}: seed {header.seed}, policy {header.policy}, "
        f"operator {header.operator} (blue system, orange operator, hatched failed)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_learning(store: ModelStore, operator: str, agent: str, skill: str, path: str) -> int:
    """Observed trial times, the fitted curve over them, and the prediction
    that was made before each trial. Returns the number of trials."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from arbitration.learning import fit_log_curve

    history = store.human_history(operator, agent, skill)
    completed = [t for t in history.trials if t.completed]
    times = [t.time for t in completed]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    k = np.arange(1, len(times) + 1)
    ax.plot(k, times, "o-", label="observed trial time")
    predicted = [(i + 1, t.prediction) for i, t in enumerate(completed) if t.prediction is not None]
    if predicted:
        ax.plot(*zip(*predicted, strict=True), "s--", label="prediction N(j) before the trial")
    if len(times) >= 2:
        a, b = fit_log_curve(times)
        grid = np.linspace(1, len(times) + 1, 200)
        ax.plot(grid, a * np.log(grid) + b, "-", alpha=0.6, label=f"fit {a:.1f} ln k + {b:.1f}")
    ax.set_xlabel("trial k")
    ax.set_ylabel("time (s)")
    ax.set_title(f"{operator}: {skill}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return len(times)
