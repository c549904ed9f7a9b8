"""The console in headless Chromium (tests/executive/browser.py): a person
accepts the offered grasp and does it with the keyboard, takes over the
robot's acquisition, drives the eye a little with the mouse, idles past the
take-back deadline and is taken back;
their trials are in the store under their name, and the log reads back
with `inspect`. The screenshot in docs/console.md is this test's
(UPDATE_DOCS_SCREENSHOT=1 copies it there)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import time
from pathlib import Path

import pytest

from arbitration.store import ModelStore
from tests.console.serve import console
from tests.executive.browser import headless_chromium
from tests.executive.test_cli import executive

ROOT = Path(__file__).resolve().parents[2]
MISSION = ROOT / "tests" / "console" / "data" / "take_back.yaml"
TWO_ROBOTS = ROOT / "tests" / "console" / "data" / "two_robots.yaml"
SLOW_HAND = ROOT / "tests" / "console" / "data" / "slow_hand.yaml"
SCREENSHOT = ROOT / "docs" / "console.png"


def _state(driver):
    return driver.execute_script("return window.consoleState")


def _log(driver):
    return driver.execute_script("return window.consoleLog")


def _until(driver, what, timeout=30.0):
    """The first state (or True) `what(state)` gives, waiting for it."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = _state(driver)
        found = state is not None and what(state)
        if found:
            return found
        time.sleep(0.05)
    raise AssertionError(f"timed out; last state: {json.dumps(_state(driver))[:400]}")


def _hold(driver, key, seconds, fine=False):
    """Hold `key` (with Shift for a fine motion) for about `seconds`."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    chain = ActionChains(driver)
    if fine:
        chain.key_down(Keys.SHIFT)
    chain.key_down(key).pause(seconds).key_up(key)
    if fine:
        chain.key_up(Keys.SHIFT)
    chain.perform()


def _press(driver, key):
    from selenium.webdriver.common.action_chains import ActionChains

    ActionChains(driver).send_keys(key).perform()


def _chord(driver, modifier, key):
    """Press `key` with `modifier` (Keys.CONTROL, ALT, META) held, as a person does."""
    from selenium.webdriver.common.action_chains import ActionChains

    ActionChains(driver).key_down(modifier).send_keys(key).key_up(modifier).perform()


def _record_sent(driver):
    """From now on, keep every message the page sends (window.consoleSent)."""
    driver.execute_script(
        "window.consoleSent = []; const send = WebSocket.prototype.send;"
        "WebSocket.prototype.send = function (data) {"
        "  window.consoleSent.push(JSON.parse(data)); return send.call(this, data); };"
    )


def _sent(driver):
    return driver.execute_script("return window.consoleSent")


def _hold_mouse(driver, at, seconds):
    """Hold the mouse button on the map at world point `at` for `seconds`."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    canvas = driver.find_element(By.ID, "world")
    x, y = driver.execute_script(  # the canvas's pixels, as the page shows them
        "const c = document.getElementById('world'), r = c.getBoundingClientRect();"
        "const p = window.consoleView.px(arguments[0], arguments[1]);"
        "return [p[0] * r.width / c.width, p[1] * r.height / c.height];", *at)
    width, height = canvas.size["width"], canvas.size["height"]
    chain = ActionChains(driver).move_to_element_with_offset(canvas, x - width / 2, y - height / 2)
    chain.click_and_hold().pause(seconds).release().perform()


def _steer_arm_to_goal(driver, tolerance=0.004):
    """Arrow keys until the hand is within `tolerance` of the goal."""
    from selenium.webdriver.common.keys import Keys

    for _ in range(60):
        state = _state(driver)
        goal, arm = state["active"]["goal"], state["world"]["agents"]["manipulator"]["arm"]
        speed = state["active"]["speed"]
        for axis, plus, minus in (("x", Keys.ARROW_RIGHT, Keys.ARROW_LEFT),
                                  ("y", Keys.ARROW_UP, Keys.ARROW_DOWN)):  # fmt: skip
            error = goal[axis] - arm[axis]
            if abs(error) <= tolerance:
                continue
            fine = abs(error) < 0.02
            pace = speed * (0.2 if fine else 1.0)
            _hold(driver, plus if error > 0 else minus, min(2.0, 0.7 * abs(error) / pace), fine)
            time.sleep(0.3)  # the next state shows where the hand stopped
            break
        else:
            return
    raise AssertionError("the keys did not bring the hand to the beam's middle")


@pytest.mark.slow
def test_a_person_grasps_by_keys_takes_over_and_is_taken_back(tmp_path):
    from selenium.webdriver.common.by import By

    store, log = tmp_path / "store.sqlite", tmp_path / "run.jsonl"
    with headless_chromium(1280, 1100) as driver, console(
        MISSION, "--operator", "grace", "--store", store, "--log", log, "--speed", "0.5"
    ) as running:
        driver.get(running.url)
        # the pre-scripted grasp is offered: accept it with Y
        offer = _until(driver, lambda s: s["offer"])
        assert offer["skill"] == "manipulator.grasp" and not offer["may_decline"]
        assert driver.find_element(By.ID, "decline").get_attribute("disabled")
        _press(driver, "y")
        active = _until(driver, lambda s: s["active"])
        assert active["skill"] == "manipulator.grasp" and active["goal"] is not None
        _steer_arm_to_goal(driver)
        screenshot = tmp_path / "console.png"
        driver.save_screenshot(str(screenshot))
        _press(driver, "g")
        _until(driver, lambda s: any(m["op"] == "result" for m in _log(driver)))
        (grasped,) = [m for m in _log(driver) if m["op"] == "result"]
        assert grasped["outcome"] == "success", grasped
        said = driver.find_element(By.CSS_SELECTOR, "#outcome div:last-child")
        assert said.text.startswith("side_0/grasp: success") and said.get_attribute("class") == "ok"
        # the robot's acquisition: take it over with T, then idle
        _until(driver, lambda s: any(t["by"] == "system" and t["running"] for t in s["tasks"]))
        _press(driver, "t")
        mine = _until(driver, lambda s: s["active"])
        assert mine["skill"] == "eye.acquire"
        assert mine["deadline"] == pytest.approx(1.001 * 11.5, abs=1e-3)  # c*N
        # the mouse held on the map drives the eye toward it, then the person idles
        eye = _state(driver)["world"]["agents"]["eye"]
        target = (eye["x"] + 0.4, eye["y"])
        _hold_mouse(driver, target, 1.0)
        time.sleep(0.3)
        moved = _state(driver)["world"]["agents"]["eye"]
        assert abs(moved["x"] - target[0]) < abs(eye["x"] - target[0]) - 0.1
        assert abs(moved["y"] - eye["y"]) < 0.05

        def two_results(state):
            found = [m for m in _log(driver) if m["op"] == "result"]
            return len(found) >= 2 and found

        results = _until(driver, two_results, 40)
        assert results[1]["outcome"] == "aborted"
        assert results[1]["duration"] > 11.5  # the person's working time, on the server's clock
        why = "taken back: the operator was over c*N = 11.5 s"
        assert results[1]["detail"] == why  # as the log says it
        assert f"aborted ({why})" in driver.find_element(By.ID, "outcome").text
        _until(driver, lambda s: any(m["op"] == "end" for m in _log(driver)), 40)
        assert driver.find_element(By.ID, "status").text == "mission SUCCESS"
        assert running.wait() == 0
        # the server has stopped: the page keeps the mission's outcome shown
        stopped = "mission SUCCESS — the console has stopped"
        deadline = time.monotonic() + 10
        while driver.find_element(By.ID, "status").text != stopped:
            assert time.monotonic() < deadline, driver.find_element(By.ID, "status").text
            time.sleep(0.1)
        assert [m for m in _log(driver) if m["op"] == "error"] == []
    if os.environ.get("UPDATE_DOCS_SCREENSHOT"):
        shutil.copy(screenshot, SCREENSHOT)
    decisions = [json.loads(line) for line in log.read_text().splitlines()
                 if '"event":"decision"' in line]  # fmt: skip
    assert [(d["kind"], d["initiator"]) for d in decisions] == [
        ("script", "script"), ("policy", "system"), ("takeover", "operator"),
        ("take_back", "system"),
    ]
    with ModelStore(str(store)) as models:
        grasps = models.human_history("grace", "manipulator", "manipulator.grasp")
        acquires = models.human_history("grace", "eye", "eye.acquire")
    assert len(grasps.times) == 1 and grasps.trials[0].completed
    assert len(acquires.trials) == 1 and not acquires.trials[0].completed
    inspected = executive("inspect", log, "--attempts")
    assert inspected.returncode == 0, inspected.stderr
    assert "grace" in inspected.stdout and "aborted" in inspected.stdout


@pytest.mark.slow
def test_keys_with_ctrl_alt_or_meta_are_the_browsers_not_the_tasks(tmp_path):
    """Ctrl+C (copy) in a crane.brace once sent `clamp`, Ctrl+G a `grip`:
    a key with Ctrl, Alt or Meta held sends nothing; the task goes on."""
    from selenium.webdriver.common.keys import Keys

    with headless_chromium(1280, 1100) as driver, console(
        MISSION, "--operator", "grace", "--speed", "0.5"
    ) as running:
        driver.get(running.url)
        offer = _until(driver, lambda s: s["offer"])
        _record_sent(driver)
        for modifier, key in ((Keys.CONTROL, "y"), (Keys.ALT, "y"), (Keys.META, "y")):
            _chord(driver, modifier, key)
        time.sleep(0.5)
        assert _sent(driver) == []
        _press(driver, "y")  # a plain Y accepts
        _until(driver, lambda s: s["active"])
        accept = {"op": "accept", "node": offer["node"], "offer": offer["id"]}  # the one shown
        assert [m for m in _sent(driver) if m["op"] != "drive"] == [accept]
        for modifier, key in ((Keys.CONTROL, "c"), (Keys.CONTROL, "g"), (Keys.ALT, "g"),
                              (Keys.META, "g"), (Keys.CONTROL, " "), (Keys.CONTROL, "t"),
                              (Keys.CONTROL, "r"), (Keys.CONTROL, "v")):  # fmt: skip
            _chord(driver, modifier, key)
        time.sleep(1.0)
        sent = [m for m in _sent(driver) if m["op"] != "drive"]
        assert sent == [accept]
        assert all(m["vx"] == m["vy"] == m["w"] == 0 for m in _sent(driver) if m["op"] == "drive")
        assert [m for m in _log(driver) if m["op"] in ("result", "error")] == []
        assert _state(driver)["active"]["running"]
        # Shift still drives finely: held with an arrow it moves the hand
        before = _state(driver)["world"]["agents"]["manipulator"]["arm"]["x"]
        _hold(driver, Keys.ARROW_RIGHT, 0.5, fine=True)
        time.sleep(0.3)
        after = _state(driver)["world"]["agents"]["manipulator"]["arm"]["x"]
        assert after > before
        drives = [m for m in _sent(driver) if m["op"] == "drive" and m["vx"] > 0]
        assert drives and drives[0]["vx"] == pytest.approx(0.2 * _state(driver)["active"]["speed"])


@pytest.mark.slow
def test_a_slow_hand_sees_the_time_left_and_the_robot_takes_the_task_it_left(tmp_path):
    """`--answer-within 3`: the offer shows the seconds left, counting down;
    the person waits too long, the offer closes, the robot moves and the
    decisions say why; a late Y sends nothing (the page shows no offer) and
    tells the person so. (The server's refusal of a late answer naming a
    closed offer is tests/console/test_local.py's.)"""
    from selenium.webdriver.common.by import By

    log = tmp_path / "run.jsonl"
    with headless_chromium(1280, 1100) as driver, console(
        SLOW_HAND, "--operator", "grace", "--log", log, "--answer-within", "3", "--speed", "4"
    ) as running:
        driver.get(running.url)
        offer = _until(driver, lambda s: s["offer"])
        assert offer["skill"] == "manipulator.move" and offer["may_decline"]
        assert offer["answer_within"] == 3
        text = driver.find_element(By.ID, "offer-text").text
        assert "answer within" in text and "or the robots do it" in text, text
        first = int(text.split("answer within ")[1].split()[0])
        time.sleep(1.5)  # a slow hand: still thinking
        later = driver.find_element(By.ID, "offer-text").text
        assert int(later.split("answer within ")[1].split()[0]) < first, (text, later)
        _until(driver, lambda s: s["offer"] is None, 10)
        robots = _until(driver, lambda s: [t for t in s["tasks"] if t["by"] == "system"], 10)
        assert robots[0]["skill"] == "manipulator.move"
        # the page says the offer closed, and why
        closed = [m for m in _log(driver) if m["op"] == "closed"]
        assert [(m["id"], m["declined"]) for m in closed] == [(offer["id"], True)]
        told = driver.find_element(By.ID, "outcome").text
        assert "declined for you (no answer within 3 s): the robots do it" in told, told
        _record_sent(driver)
        _press(driver, "y")  # too late: the page knows no offer now
        time.sleep(0.5)
        assert [m for m in _sent(driver) if m["op"] in ("accept", "decline")] == []
        assert "no task is offered to you now" in driver.find_element(By.ID, "flash").text
        assert driver.find_element(By.ID, "outcome").text == told  # what happened stays shown
        panel = driver.find_element(By.ID, "decisions").text
        assert "no answer within 3 s" in panel, panel
        _until(driver, lambda s: any(m["op"] == "end" for m in _log(driver)), 60)
        assert running.wait() == 0
    decisions = [json.loads(line) for line in log.read_text().splitlines()
                 if '"event":"decision"' in line]  # fmt: skip
    assert [(d["kind"], d["choice"], d["reason"]) for d in decisions][:2] == [
        ("policy", "operator", decisions[0]["reason"]),
        ("decline", "autonomous", "no answer within 3 s")]  # fmt: skip
    # 3 s of the server's clock; simulated time may lag it on a busy machine
    assert 2.0 <= decisions[1]["t"] - decisions[0]["t"] <= 6.0
    assert json.loads(log.read_text().splitlines()[0])["answer_within"] == 3.0
    assert not [line for line in log.read_text().splitlines() if '"by":"grace"' in line]


@pytest.mark.slow
def test_a_person_who_leaves_the_page_and_comes_back_drives_again(tmp_path):
    """The person goes to another address in the same tab mid-grasp: the
    page closes its connection as it leaves (a page the browser keeps for
    its back button held the controls, and a new page only watched), so
    the server takes it as the person leaving: their attempt is aborted.
    Back at the console's address, the new page drives, is told how the
    attempt they left ended, and the grasp, offered again, is theirs."""
    from selenium.webdriver.common.by import By

    log = tmp_path / "run.jsonl"
    with headless_chromium(1280, 1100) as driver, console(
        MISSION, "--operator", "grace", "--log", log, "--speed", "0.5"
    ) as running:
        driver.get(running.url)
        first = _until(driver, lambda s: s["offer"])
        _press(driver, "y")
        _until(driver, lambda s: s["active"])
        driver.get("about:blank")  # another address, in the same tab
        time.sleep(2.0)
        driver.get(running.url)  # and back
        again = _until(driver, lambda s: s["role"] == "driver" and s["offer"] and s)["offer"]
        assert again["node"] == first["node"] and again["id"] > first["id"]
        assert driver.find_element(By.ID, "role").text == "you drive"
        (left,) = [m for m in _log(driver) if m["op"] == "result"]  # told on coming back
        assert (left["outcome"], left["detail"]) == (
            "failure", "aborted: the operator's console disconnected")
        assert "aborted: the operator's console disconnected" in \
            driver.find_element(By.ID, "outcome").text  # fmt: skip
        _press(driver, "y")
        mine = _until(driver, lambda s: s["active"])
        assert mine["node"] == first["node"] and mine["spent"] < 2.0  # a new attempt
        running.process.send_signal(signal.SIGINT)
        assert running.wait() == 130
    attempts = [json.loads(line) for line in log.read_text().splitlines()
                if '"event":"attempt"' in line and '"by":"grace"' in line]  # fmt: skip
    assert attempts[0]["detail"] == "aborted: the operator's console disconnected"
    assert executive("inspect", log).returncode == 0


@pytest.mark.slow
def test_a_watching_tab_that_comes_to_drive_answers_the_offer_it_watched(tmp_path):
    """Two tabs: the second watches, and its Y on the grasp (which no one
    may decline, so it stays open for whoever drives) sends nothing and
    says why. The first tab closes: the second drives, and its Y now
    accepts that same offer."""
    from selenium.webdriver.common.by import By

    with headless_chromium(1280, 1100) as driver, console(
        MISSION, "--operator", "grace", "--speed", "0.5"
    ) as running:
        driver.get(running.url)
        offer = _until(driver, lambda s: s["offer"])
        first = driver.current_window_handle
        driver.switch_to.new_window("tab")
        driver.get(running.url)
        _until(driver, lambda s: s["role"] == "watcher" and s["offer"])
        assert driver.find_element(By.ID, "offer-title").text.lower() == \
            "offered to the console that drives"  # fmt: skip
        _record_sent(driver)
        _press(driver, "y")
        time.sleep(0.3)
        assert _sent(driver) == []
        said = driver.find_element(By.ID, "flash").text
        assert said == "you are watching: another console drives"
        second = driver.current_window_handle
        driver.switch_to.window(first)
        driver.close()  # the driving tab
        driver.switch_to.window(second)
        _until(driver, lambda s: s["role"] == "driver")
        assert _state(driver)["offer"]["id"] == offer["id"]  # the same offer, still open
        _press(driver, "y")
        mine = _until(driver, lambda s: s["active"])
        assert mine["node"] == offer["node"]
        assert [m for m in _sent(driver) if m["op"] == "accept"] == [
            {"op": "accept", "node": offer["node"], "offer": offer["id"]}]  # fmt: skip
        running.process.send_signal(signal.SIGINT)
        assert running.wait() == 130


@pytest.mark.slow
@pytest.mark.parametrize("window", [(1024, 700), (600, 900)])
def test_on_a_small_window_the_page_fits_and_the_map_holds_still_while_the_person_drives(
    window, tmp_path,
):
    """A laptop's half screen (1024 x 700) and a narrow window (600 wide,
    the columns stacked): nothing is cut off at the side, and the task
    (what it asks, how it ended) is in view without scrolling; the map,
    drawn smaller, keeps its frame while the hand moves, and the mouse held
    on it still steers toward the world point under it; a click on the
    grip button, held as a hand holds it, sends the grip once."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    with headless_chromium(*window) as driver, console(
        MISSION, "--operator", "grace", "--speed", "0.5"
    ) as running:
        driver.get(running.url)
        _until(driver, lambda s: s["offer"])
        _press(driver, "y")
        _until(driver, lambda s: s["active"])
        time.sleep(0.3)
        width = driver.execute_script(
            "const d = document.documentElement; return [d.scrollWidth, d.clientWidth];")
        assert width[0] <= width[1], width  # no part of the page off to the side
        for panel in ("task-text", "hint", "offer-text"):
            right = driver.execute_script(
                "return document.getElementById(arguments[0]).getBoundingClientRect().right;",
                panel)  # fmt: skip
            assert right <= width[1], (panel, right)
        hint = driver.find_element(By.ID, "hint").text
        assert "then G to grip" in hint, hint
        height = driver.execute_script("return window.innerHeight")
        for panel in ("task-text", "hint", "acts", "outcome"):
            bottom = driver.execute_script(
                "return document.getElementById(arguments[0]).getBoundingClientRect().bottom;",
                panel)  # fmt: skip
            assert bottom <= height, (panel, bottom, height)  # in view, no scrolling
        canvas = driver.find_element(By.ID, "world")
        assert canvas.size["width"] < 640  # drawn smaller than its pixels
        origin = driver.execute_script("return window.consoleView.px(0, 0)")
        arm = _state(driver)["world"]["agents"]["manipulator"]["arm"]
        _hold(driver, Keys.ARROW_LEFT, 1.0)
        time.sleep(0.3)
        moved = _state(driver)["world"]["agents"]["manipulator"]["arm"]
        assert moved["x"] < arm["x"] - 0.02  # the hand moved
        assert driver.execute_script("return window.consoleView.px(0, 0)") == origin
        target = (moved["x"] + 0.1, moved["y"])
        _hold_mouse(driver, target, 1.0)
        time.sleep(0.3)
        steered = _state(driver)["world"]["agents"]["manipulator"]["arm"]
        assert abs(steered["x"] - target[0]) < abs(moved["x"] - target[0]) - 0.03
        assert abs(steered["y"] - target[1]) < 0.03  # toward the point under the mouse
        _record_sent(driver)
        grip = driver.find_element(By.CSS_SELECTOR, "#acts button")
        ActionChains(driver).click_and_hold(grip).pause(0.3).release().perform()
        _until(driver, lambda s: any(m["op"] == "result" for m in _log(driver)))
        assert [m for m in _sent(driver) if m["op"] == "act"] == [{"op": "act", "action": "grip"}]
        running.process.send_signal(signal.SIGINT)
        assert running.wait() == 130


def _robot_nodes(state):
    return sorted(t["node"] for t in state["tasks"] if t["by"] == "system" and t["running"])


@pytest.mark.slow
def test_a_person_takes_over_the_robot_task_they_click_and_a_stale_click_is_refused(tmp_path):
    """Two robot tasks at once: each has its own Take over, naming its agent
    and node; T does not guess which. A click on a task that has ended
    since the page drew it is refused (shown on the page), taking nothing."""
    from selenium.webdriver.common.by import By
    from websockets.sync.client import connect

    log = tmp_path / "run.jsonl"
    with headless_chromium(1280, 1100) as driver, console(
        TWO_ROBOTS, "--operator", "hal", "--log", log
    ) as running:
        driver.get(running.url)
        _until(driver, lambda s: len(_robot_nodes(s)) == 2)
        buttons = driver.find_elements(By.CSS_SELECTOR, "#robots button")
        named = {b.get_attribute("data-agent"): b.get_attribute("data-node") for b in buttons}
        assert sorted(named) == ["crane", "eye"]
        _record_sent(driver)
        _press(driver, "t")  # two run: the page does not guess which
        time.sleep(0.3)
        assert _sent(driver) == []
        assert "more than one robot task runs" in driver.find_element(By.ID, "flash").text
        # the page stops drawing (as a slow page would) while the crane's brace ends
        driver.execute_script(
            "const on = ws.onmessage;"
            "ws.onmessage = (e) => {"
            "  if (JSON.parse(e.data).op !== 'state' || !window.frozen) on(e); };"
            "window.frozen = true;"
        )
        with connect(running.ws, max_size=2**22) as watcher:  # the server's own view
            deadline = time.monotonic() + 30
            while named["crane"] in _robot_nodes(json.loads(watcher.recv(timeout=10))):
                assert time.monotonic() < deadline, "the brace did not end"
            (brace,) = [b for b in buttons if b.get_attribute("data-agent") == "crane"]
            brace.click()  # the brace the page still shows
            until = time.monotonic() + 10
            while not [m for m in _log(driver) if m["op"] == "error"]:
                assert time.monotonic() < until, "no refusal"
                time.sleep(0.05)
            time.sleep(0.5)
            late = json.loads(watcher.recv(timeout=10))
        assert _sent(driver) == [{"op": "take_over", "agent": "crane", "node": named["crane"]}]
        (refusal,) = [m for m in _log(driver) if m["op"] == "error"]
        assert refusal["to"] == "take_over" and named["crane"] in refusal["message"]
        assert driver.find_element(By.ID, "flash").text == refusal["message"]
        assert late["active"] is None  # nothing was taken over: not the eye's task either
        driver.execute_script("window.frozen = false;")
        _until(driver, lambda s: _robot_nodes(s) == [named["eye"]])
        (take,) = driver.find_elements(By.CSS_SELECTOR, "#robots button")
        assert take.text == "Take over (T)"
        take.click()
        mine = _until(driver, lambda s: s["active"])
        assert (mine["agent"], mine["node"]) == ("eye", named["eye"])
        assert _sent(driver)[1] == {"op": "take_over", "agent": "eye", "node": named["eye"]}
        running.process.send_signal(signal.SIGINT)
        assert running.wait() == 130
    decisions = [json.loads(line) for line in log.read_text().splitlines()
                 if '"kind":"takeover"' in line]  # fmt: skip
    assert [(d["node"], d["initiator"]) for d in decisions] == [(named["eye"], "operator")]
