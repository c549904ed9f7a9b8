"""Every world setting at each bound its Field documents (ge/le): a mission
that validates either runs or is refused as bad input, never a traceback;
settings that give no drivable clutter layout at the run's seed (a fact of
the seed, so no check of the file finds it) are bad input before anything
is written."""

from __future__ import annotations

from pathlib import Path

import annotated_types
import pytest
from pydantic import BaseModel

from executive.cli import main
from world.settings import WorldSettings

ROOT = Path(__file__).resolve().parents[2]
MISSION = """mission: bounds
agents: [manipulator, crane, eye]
calibration: {calibration}
world: {{{section}: {{{name}: {value}}}}}
skills:
  manipulator.grasp: {{mode: operator}}
  eye.acquire: {{operator_prior: 20.0}}
  manipulator.move: {{operator_prior: 45.0}}
tree:
  sequence: s
  children:
    - {{task: grasp, skill: manipulator.grasp, params: {{side: 0}}}}
    - {{task: acquire_first, skill: eye.acquire, params: {{side: 0, end: first}}}}
    - {{task: move_on, skill: manipulator.move, params: {{side: 0}}}}
"""


def documented_bounds() -> list[tuple[str, str, float]]:
    """(section, field, bound) for every ge and le of a world section's fields."""
    found = []
    for section, info in WorldSettings.model_fields.items():
        model = info.annotation
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            continue
        for name, field in model.model_fields.items():
            for rule in field.metadata:
                if isinstance(rule, annotated_types.Ge):
                    found.append((section, name, rule.ge))
                if isinstance(rule, annotated_types.Le):
                    found.append((section, name, rule.le))
    return found


def mission_at(tmp_path: Path, section: str, name: str, value: object) -> Path:
    path = tmp_path / f"{section}_{name}.yaml"
    path.write_text(
        MISSION.format(
            calibration=ROOT / "missions" / "calibration" / "square.jsonl",
            section=section,
            name=name,
            value=repr(value),  # a float's repr has the exponent's sign YAML 1.1 needs
        )
    )
    return path


def test_the_bounds_are_found():
    assert ("move", "plan_steps", 0) in documented_bounds()
    assert len(documented_bounds()) > 150


def test_a_setting_with_no_drivable_layout_is_bad_input_and_writes_nothing(tmp_path, capsys):
    mission, log = mission_at(tmp_path, "move", "plan_steps", 0), tmp_path / "run.jsonl"
    assert main(["run", str(mission), "--log", str(log)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"executive run: {mission}: world at --seed 0: ")
    assert "no drivable clutter layout" in err and "move.plan_steps" in err
    assert not log.exists()
    assert main(["calibrate", str(mission), "--runs", "1", "--out", str(tmp_path / "c.jsonl")]) == 2
    assert "no drivable clutter layout" in capsys.readouterr().err


@pytest.mark.slow
def test_a_mission_runs_or_is_refused_at_every_documented_bound(tmp_path, capsys):
    for section, name, bound in documented_bounds():
        status = main(["run", str(mission_at(tmp_path, section, name, bound))])
        err = capsys.readouterr().err
        assert status in (0, 1, 2), (section, name, bound, err)
        assert "Traceback" not in err, (section, name, bound)
