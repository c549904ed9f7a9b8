"""The run's summary: an observer of the event stream that counts what
happened, and prints it for a person."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field


@dataclass
class SkillCounts:
    trials_by: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    failures: int = 0
    catastrophic: int = 0


class Summary:
    """Counts decisions, attempts and who completed each task."""

    def __init__(self, prices=None):
        self.prices = prices
        self.skills: dict[str, SkillCounts] = defaultdict(SkillCounts)
        self.requests = 0  # the system asked the operator
        self.takeovers = 0  # the operator took control
        self.take_backs = 0
        self.attempts = 0
        self.operator_time = 0.0
        self.system_time = 0.0
        self.waits = 0
        self.end: dict | None = None
        self.header: dict | None = None

    def callback(self, event: dict) -> None:
        kind = event["event"]
        if kind == "header":
            self.header = event
        elif kind == "decision":
            if event["initiator"] == "system" and event["choice"] == "operator":
                self.requests += 1
            elif event["initiator"] == "operator":
                self.takeovers += 1
            elif event["initiator"] == "system" and "take-back" in event.get("reason", ""):
                self.take_backs += 1
        elif kind == "queued":
            self.waits += 1
        elif kind == "attempt":
            self.attempts += 1
            counts = self.skills[event["skill"]]
            duration = event["t_end"] - event["t_start"]
            if event["by"] == "system":
                self.system_time += duration
            else:
                self.operator_time += duration
            if event["outcome"] == "success":
                counts.trials_by[event["by"]] += 1
            else:
                counts.failures += 1
                counts.catastrophic += event["outcome"] == "catastrophic"
        elif kind == "end":
            self.end = event

    def flush(self) -> None:
        pass

    @property
    def catastrophic(self) -> int:
        return sum(c.catastrophic for c in self.skills.values())

    def cost(self) -> float | None:
        """Eq 1's prices applied to what the run spent."""
        if self.prices is None:
            return None
        p = self.prices
        return (
            (p.operator + p.teleoperated) * self.operator_time
            + p.autonomous * self.system_time
            + p.repair * self.catastrophic
        )

    def text(self) -> str:
        h, e = self.header or {}, self.end or {}
        lines = [
            f"mission {h.get('mission')}  seed {h.get('seed')}  policy {h.get('policy')}  "
            f"operator {h.get('operator')}",
            f"status {e.get('status')}  sim time {e.get('sim_time', 0):.1f} s  "
            f"operator time {self.operator_time:.1f} s",
            f"requests {self.requests}  operator takeovers {self.takeovers}  "
            f"take-backs {self.take_backs}  attempts {self.attempts}",
            "",
            f"{'skill':22s} {'by system':>9s} {'by operator':>11s} {'failures':>8s} "
            f"{'catastrophic':>12s}",
        ]
        for skill in sorted(self.skills):
            c = self.skills[skill]
            by_system = c.trials_by.get("system", 0)
            by_operator = sum(n for who, n in c.trials_by.items() if who != "system")
            lines.append(
                f"{skill:22s} {by_system:9d} {by_operator:11d} {c.failures:8d} {c.catastrophic:12d}"
            )
        cost = self.cost()
        if cost is not None:
            lines += [
                "",
                f"cost {cost:.1f} (operator {self.operator_time:.1f} s, "
                f"system {self.system_time:.1f} s, repairs {self.catastrophic})",
            ]
        return "\n".join(lines)
