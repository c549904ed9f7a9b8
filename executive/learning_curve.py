"""An operator's learning curve from a model store: their completed trials
of a skill (the time of each and the prediction N(j) made before it), the
fit t = a ln k + b over them, and its plot (`executive inspect --store
--operator --skill --plot`); the report draws the same curves."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from executive.errors import BadInput

if TYPE_CHECKING:
    from arbitration.store import ModelStore


@dataclass(frozen=True)
class LearningCurve:
    """An operator's completed trials of a skill: observed times, the
    prediction N(j) made before each (None where none was), and the fit
    t = a ln k + b over them (None with fewer than two trials)."""

    operator: str
    agent: str
    skill: str
    times: list[float]
    predictions: list[float | None]
    fit: tuple[float, float] | None

    def to_json(self) -> dict[str, Any]:
        return {
            "operator": self.operator,
            "agent": self.agent,
            "skill": self.skill,
            "times": self.times,
            "predictions": self.predictions,
            "fit": list(self.fit) if self.fit else None,
        }

    @property
    def fit_note(self) -> str:
        """What the fit says, in words; a rising fit is called out, since a
        learning curve is expected to fall."""
        if self.fit is None:
            return "no fit (fewer than two trials)"
        a, b = self.fit
        text = f"fit {a:.1f} ln k + {b:.1f}"
        if a > 0:
            text += ": rising, these trials got slower (noise, or few trials)"
        return text


def learning_curve(store: ModelStore, operator: str, agent: str, skill: str) -> LearningCurve:
    from arbitration.learning import fit_log_curve

    completed = [t for t in store.human_history(operator, agent, skill).trials if t.completed]
    times = [t.time for t in completed]
    return LearningCurve(
        operator,
        agent,
        skill,
        times,
        [t.prediction for t in completed],
        fit_log_curve(times) if len(times) >= 2 else None,
    )


def check_operator(store: ModelStore, operator: str) -> None:
    """A BadInput naming the store's operators if `operator` has no trial there."""
    known = store.operators()
    if operator not in known:
        held = ", ".join(known) if known else "none"
        raise BadInput(f"{store.path}: no trials of operator '{operator}' (operators: {held})")


def plot_learning(store: ModelStore, operator: str, agent: str, skill: str, path: str) -> int:
    """Observed trial times, the fitted curve over them, and the prediction
    that was made before each trial. Returns the number of trials. Raises
    BadInput naming the store's operators if `operator` is not one."""
    check_operator(store, operator)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.ticker import MaxNLocator

    curve = learning_curve(store, operator, agent, skill)
    times = curve.times
    if not times:  # an empty plot would say nothing
        theirs = [s for a, s in store.skills() if learning_curve(store, operator, a, s).times]
        raise BadInput(f"{store.path}: operator '{operator}' has no trial of {skill} "
                       f"(theirs: {', '.join(theirs)})")  # fmt: skip
    fig, ax = plt.subplots(figsize=(8, 4.5))
    k = np.arange(1, len(times) + 1)
    ax.plot(k, times, "o-", label="observed trial time")
    predicted = [(i + 1, p) for i, p in enumerate(curve.predictions) if p is not None]
    if predicted:
        ax.plot(*zip(*predicted, strict=True), "s--", label="prediction N(j) before the trial")
    if curve.fit is not None:
        a, b = curve.fit
        grid = np.linspace(1, len(times) + 1, 200)
        ax.plot(grid, a * np.log(grid) + b, "-", alpha=0.6, label=curve.fit_note)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # trials are whole
    ax.set_xlabel("trial k")
    ax.set_ylabel("time (s)")
    ax.set_title(f"{operator}: {skill}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return len(times)
