"""Counts and lists as the commands say them."""

from executive.words import counted, listed


def test_a_count_takes_the_plural_but_for_one():
    assert [counted(n, "warning") for n in (0, 1, 2)] == ["0 warnings", "1 warning", "2 warnings"]
    assert counted(1, "person", "people") == "1 person"
    assert counted(3, "person", "people") == "3 people"


def test_a_list_is_joined_with_and():
    assert [listed(items) for items in (["a"], ["a", "b"], ["a", "b", "c"])] == [
        "a", "a and b", "a, b and c"]  # fmt: skip
