"""Operator profile files read as strictly as missions: YAML refusals and
the world's profile errors, each at its line and column, all at once."""

from pathlib import Path

import pytest

from trees.errors import MissionError
from trees.profiles import load_operator_profiles
from world import ACTIONS, OperatorProfile

SHIPPED = Path(__file__).resolve().parents[2] / "missions" / "operators.yaml"

GOOD = """\
novice:
  hand_mass: 5.0
  skills:
    manipulator:
      dock: {curve: {family: log, a: -20, b: 90, floor: 25}}
    crane:
      brace: {curve: {family: power, first: 40, asymptote: 15, rate: 0.5}}
"""


def errors_of(text: str, path: str = "ops.yaml") -> list[str]:
    with pytest.raises(MissionError) as info:
        load_operator_profiles(path, text)
    return [str(e) for e in info.value.errors]


def test_the_shipped_profiles_pass_the_strict_reader():
    profiles = load_operator_profiles(str(SHIPPED))
    assert {"novice", "intermediate", "expert", "noisy"} <= set(profiles)
    for profile in profiles.values():
        for skill in ACTIONS:
            profile.skill(skill)  # every skill of the world has a curve


def test_a_good_file_gives_its_profiles():
    profiles = load_operator_profiles("ops.yaml", GOOD)
    assert list(profiles) == ["novice"]
    assert profiles["novice"].skill("crane.brace").curve(1) == 40
    assert profiles["novice"].noise == 0.2  # the model's default


def test_a_duplicate_key_is_refused_at_its_line():
    text = GOOD.replace("  hand_mass: 5.0\n", "  hand_mass: 5.0\n  hand_mass: 6.0\n")
    assert errors_of(text) == [
        "ops.yaml:3:3: duplicate key 'hand_mass' (first at line 2, column 3)"
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "a: &p {skills: {}}\nb: *p\n",
            "ops.yaml:1:4: anchors and aliases (&name, *name) are not allowed in operator "
            "profile files",
        ),
        (
            "a:\n  <<: {noise: 0.1}\n  skills: {}\n",
            "ops.yaml:2:3: merge keys (<<) are not allowed in operator profile files",
        ),
        (
            "a: !!python/object/apply:os.system [echo]\n",
            "ops.yaml:1:4: tag tag:yaml.org,2002:python/object/apply:os.system is not "
            "allowed: only plain YAML data",
        ),
        ("", "ops.yaml:1:1: the file is empty: no operator profile in it"),
        ("a: [1\n", "ops.yaml:2:1: invalid YAML"),
    ],
)
def test_yaml_beyond_plain_data_is_refused_at_its_line(text, expected):
    errors = errors_of(text)
    assert len(errors) == 1 and errors[0].startswith(expected), errors


def test_profile_errors_are_located_and_reported_at_once():
    text = (
        "novice:\n"  # 1
        "  hand_mass: -2.0\n"  # 2: a value out of range, at the value
        "  noize: 0.1\n"  # 3: an unknown field, at the key
        "  skills:\n"  # 4
        "    manipulator:\n"  # 5
        "      dokc: {curve: {family: log, a: -1, b: 3, floor: 1}}\n"  # 6: unknown skill
        "    crane:\n"  # 7
        "      brace: {curve: {family: power, first: 40, asymptote: 15}}\n"  # 8: no rate
        "expert:\n"  # 9
        "  noise: 0.2\n"  # 10: no skills
    )
    errors = errors_of(text)
    assert errors[0] == "ops.yaml:2:14: novice.hand_mass: must be >= 0.01"
    assert errors[1] == (
        "ops.yaml:3:3: novice: unknown key 'noize' (did you mean 'noise'?); valid keys: "
        + ", ".join(OperatorProfile.model_fields)
    )
    assert errors[2] == (
        "ops.yaml:6:7: novice.skills.manipulator: unknown key 'dokc' (did you mean 'dock'?); "
        "valid keys: grasp, dock, release, move"
    )
    # a missing key is reported at the mapping that lacks it; the curve's
    # discriminator tag is no part of the path
    assert errors[3] == "ops.yaml:8:22: novice.skills.crane.brace.curve.rate: field required"
    assert errors[4] == "ops.yaml:10:3: expert.skills: field required"
    assert len(errors) == 5, errors


def test_an_unknown_agent_is_one_error_at_its_key_as_a_mission_says_it():
    """Not one `unknown skill` line per action under the misspelt agent."""
    assert errors_of(GOOD.replace("    crane:", "    crnae:")) == [
        "ops.yaml:6:5: novice.skills: unknown key 'crnae' (did you mean 'crane'?); "
        "valid keys: manipulator, crane, eye"
    ]


@pytest.mark.parametrize(
    ("curve", "expected"),
    [
        (
            "{family: lgo, a: -20, b: 90, floor: 25}",
            "ops.yaml:5:30: novice.skills.manipulator.dock.curve.family: 'lgo' is not one of "
            "log, power, exponential (did you mean 'log'?)",
        ),
        (
            "{family: 5, a: -20, b: 90, floor: 25}",
            "ops.yaml:5:30: novice.skills.manipulator.dock.curve.family: 5 is not one of "
            "log, power, exponential",
        ),
        (
            "{a: -20, b: 90, floor: 25}",
            "ops.yaml:5:21: novice.skills.manipulator.dock.curve.family: field required "
            "(one of log, power, exponential)",
        ),
        ("log", "ops.yaml:5:21: novice.skills.manipulator.dock.curve: must be a mapping"),
    ],
)
def test_a_curve_says_its_families_and_keys_in_words(curve, expected):
    """Not pydantic's `Input tag 'lgo' found using 'family' does not match
    any of the expected tags` nor `Unable to extract tag`."""
    text = GOOD.replace("{family: log, a: -20, b: 90, floor: 25}", curve)
    assert errors_of(text) == [expected]


def test_an_unknown_key_of_a_curve_names_the_keys_of_its_family():
    text = GOOD.replace("floor: 25}", "flor: 25}")
    assert errors_of(text) == [
        "ops.yaml:5:21: novice.skills.manipulator.dock.curve.floor: field required",
        "ops.yaml:5:50: novice.skills.manipulator.dock.curve: unknown key 'flor' "
        "(did you mean 'floor'?); valid keys: family, a, b, floor",
    ]


def test_a_mission_file_is_said_to_be_one_in_one_line():
    mission = SHIPPED.parent / "square.yaml"
    with pytest.raises(MissionError) as info:
        load_operator_profiles(str(mission))
    assert [str(e) for e in info.value.errors] == [
        f"{mission}:5:1: not an operator profile file: it looks like a mission (it has "
        "mission: and tree:), not a mapping of operator name -> profile"
    ]


def test_an_operator_named_mission_is_still_a_profile():
    profiles = load_operator_profiles("ops.yaml", GOOD.replace("novice:", "mission:"))
    assert list(profiles) == ["mission"]


def test_a_file_that_is_not_a_mapping_of_profiles_is_refused():
    assert errors_of("- novice\n") == [
        "ops.yaml:1:1: (top level): must be a mapping of operator name -> profile"
    ]


def test_an_unreadable_file_is_a_located_error(tmp_path):
    path = str(tmp_path / "missing.yaml")
    with pytest.raises(MissionError) as info:
        load_operator_profiles(path)
    assert str(info.value).startswith(f"{path}:1:1: cannot read")


@pytest.mark.parametrize(
    ("key", "shown", "message"),
    [
        ("system", "system", "'system' names the robot in the logs"),
        ('" system "', " system ", "'system' names the robot in the logs"),
        ('""', "''", "an operator's name must not be empty"),
        ('"bad\\e[31mred"', "'bad\\x1b[31mred'", "must not hold control characters"),
        ('"a\\u0007"', "'a\\x07'", "must not hold control characters"),
    ],
)
def test_an_operator_name_the_logs_could_not_tell_apart_is_refused_at_its_key(key, shown, message):
    """`system` was logged as the robot's attempt (`"by": "system"`); an
    escape sequence in a name was printed raw, here and by every command."""
    text = GOOD.replace("novice:", f"{key}:")
    [error] = errors_of(text)
    assert error.startswith(f"ops.yaml:1:1: {shown}: ") and message in error, error
    assert error.isprintable()
