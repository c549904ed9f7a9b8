"""`executive report`: the page holds everything inline and loads nothing;
in a real browser (headless Chromium) its scrubber, moved by clicks or
keys, shows the tree's state and the world's that `executive inspect --at`
prints, and a drawing of the scene then; a decision's click shows every
input, the filters filter, and the timeline is drawn (its screenshot in
docs/ comes from here: UPDATE_DOCS_SCREENSHOT=1)."""

from __future__ import annotations

import itertools
import json
import os
import re
import shutil
from pathlib import Path

import pytest

from arbitration.store import ModelStore
from executive import inspection
from executive.log import read_log
from executive.report_html import render_report, report_data
from tests.executive.browser import headless_chromium
from tests.executive.long_log import write_long_log
from tests.executive.test_cli import ROOT, SQUARE, executive
from trees.events import ATTEMPT_OUTCOMES

SCREENSHOT = ROOT / "docs" / "report.png"
SYSTEM_BLUE, OPERATOR_ORANGE = (0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E)


@pytest.fixture(scope="module")
def square_run(tmp_path_factory):
    """A square run with a store, and its report (with learning curves)."""
    folder = tmp_path_factory.mktemp("square")
    log, store, page = folder / "run.jsonl", folder / "models.sqlite", folder / "run.html"
    assert executive("run", SQUARE, "--log", log, "--store", store).returncode == 0
    made = executive("report", log, "--store", store, "-o", page)
    assert made.returncode == 0, made.stderr
    assert f"written to {page}" in made.stdout
    return log, store, page


def test_the_page_is_self_contained(square_run):
    _, _, page = square_run
    text = page.read_text(encoding="utf-8")
    assert "<script src" not in text and "<link" not in text and "@import" not in text
    # the one address in the page is SVG's namespace name, which nothing fetches
    assert set(re.findall(r"https?://[^\s\"')]+", text)) == {"http://www.w3.org/2000/svg"}
    data = json.loads(re.search(r'id="run-data">(.*?)</script>', text, re.S).group(1))
    assert data["attempts"] and data["decisions"] and data["curves"]
    assert all(c["operator"] == "novice" for c in data["curves"])


def test_log_text_cannot_end_the_pages_script(square_run):
    log = read_log(str(square_run[0]))
    data = report_data(log)
    data["summary"] += "</script><script>alert(1)</script>"
    data["decisions"][0]["reason"] = "</script><b>not markup</b>"
    page = render_report(data)
    assert page.count("</script>") == 2  # the data's and the code's, nothing else
    assert "<b>not markup</b>" not in page


def test_the_title_and_the_cause_are_text_not_markup(square_run):
    # a crafted log's names and a failure's detail land in the page's title and
    # cause line, outside the script's data: each must be escaped there
    data = report_data(read_log(str(square_run[0])))
    data["header"]["mission"] = "<b>mission</b>"
    data["header"]["operator"] = "<i>ann</i>"
    data["cause"] = "dock gave up; its last attempt: <img src=x onerror=alert(1)>"
    page = render_report(data)
    head = page[page.index("<title>"):page.index("</title>")]
    assert "<b>" not in head and "&lt;b&gt;mission&lt;/b&gt;" in head and "&lt;i&gt;" in head
    cause = page[page.index('id="cause"'):]
    cause = cause[:cause.index("</div>")]
    assert "<img" not in cause and "&lt;img src=x onerror=alert(1)&gt;" in cause


def test_log_text_with_a_comment_opener_leaves_the_data_json(square_run):
    """`<!--` was written `<\\!--`, which is no JSON: the page was blank."""
    data = report_data(read_log(str(square_run[0])))
    data["summary"] += " <!-- <script> </script> <!--"
    data["decisions"][0]["reason"] = "<!--"
    page = render_report(data)
    embedded = re.search(r'id="run-data">(.*?)</script>', page, re.S).group(1)
    assert "<" not in embedded
    assert json.loads(embedded) == json.loads(json.dumps(data))


def test_an_attempt_outcome_no_run_writes_is_damage_before_the_page(square_run, tmp_path):
    """An outcome with whitespace stopped the page's script (a class name
    of it: InvalidCharacterError); the reader takes only a run's outcomes."""
    lines = Path(square_run[0]).read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if '"event":"attempt"' in line)
    lines[i] = lines[i].replace('"outcome":"', '"outcome":"a b ', 1)
    log = tmp_path / "odd.jsonl"
    log.write_text("\n".join(lines) + "\n")
    contents = read_log(str(log))
    assert (contents.damage or "").startswith(f"{log}:{i + 1}: attempt event with outcome 'a b ")
    made = executive("report", log, "-o", tmp_path / "odd.html")
    assert made.returncode == 0 and "Traceback" not in made.stderr
    data = json.loads(
        re.search(r'id="run-data">(.*?)</script>', (tmp_path / "odd.html").read_text(), re.S)[1]
    )
    assert all(a["outcome"] in ATTEMPT_OUTCOMES for a in data["attempts"])


def test_a_log_cut_before_its_end_reads_as_not_ended_everywhere_on_the_page(
    square_run, tmp_path
):
    """The facts line said `no end` and the log's time, the summary block
    `status None  sim time 0.0 s`: both say not ended, at the last event."""
    cut = tmp_path / "cut.jsonl"
    cut.write_bytes(Path(square_run[0]).read_bytes()[:40000])
    page = tmp_path / "cut.html"
    made = executive("report", cut, "-o", page)
    assert made.returncode == 0 and "Traceback" not in made.stderr
    contents = read_log(str(cut))
    last = max(getattr(e, "t_end", getattr(e, "t", 0.0)) for e in contents.events[1:])
    text = page.read_text(encoding="utf-8")
    facts = re.search(r'<div class="facts">(.*?)</div>', text, re.S)[1]
    assert f"not ended (the log stops early),\n{last:.1f} simulated seconds" in facts
    summary = re.search(r'<pre id="summary">(.*?)</pre>', text, re.S)[1]
    assert f"status not ended (the log stops early)  sim time {last:.1f} s  " in summary
    assert "None" not in summary


def test_a_store_without_the_runs_operator_is_refused_naming_its_operators(square_run, tmp_path):
    log, store, _ = square_run
    other = tmp_path / "other.jsonl"
    assert executive("run", SQUARE, "--operator", "expert", "--log", other).returncode == 0
    done = executive("report", other, "--store", store, "-o", tmp_path / "x.html")
    assert done.returncode == 2 and "operator 'expert'" in done.stderr
    assert "(operators: novice)" in done.stderr and not (tmp_path / "x.html").exists()
    none = tmp_path / "none.sqlite"
    missing = executive("report", log, "--store", none, "-o", tmp_path / "y.html")
    assert missing.returncode == 2 and "no such model store" in missing.stderr


def _tree_shown(driver) -> str:
    return driver.execute_script("return document.getElementById('tree-state').textContent")


def _inspect_at(log: Path, t: str) -> str:
    """The tree `inspect --at` prints (before the world's state, which follows
    a blank line)."""
    done = executive("inspect", log, "--at", t)
    assert done.returncode == 0, done.stderr
    first, _, rest = done.stdout.partition("\n")
    assert first == f"tree at t = {float(t):g} s"
    tree, _, world = rest.partition("\n\nworld at t = ")
    assert world.startswith(f"{float(t):g} s")
    return tree.rstrip("\n")


def _detail(driver, panel: str) -> dict[str, object]:
    """A detail panel's rows as the log's values (numbers read back as numbers)."""
    rows = driver.execute_script(
        "return [...document.querySelectorAll(`#${arguments[0]} tr`)]"
        ".map(tr => [...tr.children].map(td => td.textContent))",
        panel,
    )

    def value(text: str) -> object:
        if text == "null":
            return None
        return float(text) if re.fullmatch(r"-?\d+(\.\d+)?(e[-+]?\d+)?", text) else text

    return {key: value(text) for key, text in rows}


def _six_digits(value: object) -> object:
    """A logged value as a detail panel shows it: numbers to six significant digits."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    return pytest.approx(value, rel=5e-6) if number else value


def _open(driver, page: Path) -> None:
    driver.get(page.as_uri())
    assert driver.execute_script("return document.body.dataset.ready") == "true"
    assert driver.execute_script("return performance.getEntriesByType('resource').length") == 0


def _has_colour(png: Path, rgb: tuple[int, int, int]) -> bool:
    import matplotlib.image
    import numpy as np

    pixels = (matplotlib.image.imread(png)[:, :, :3] * 255).round().astype(int)
    return bool(np.all(np.abs(pixels - np.array(rgb)) <= 2, axis=-1).any())


@pytest.mark.slow
def test_in_chromium_the_scrubber_shows_what_inspect_at_prints(square_run, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    log, store, page = square_run
    with headless_chromium() as driver:
        _open(driver, page)
        scrubber = driver.find_element(By.ID, "scrubber")
        width = scrubber.size["width"]
        seen = []
        # three times, reached as a person would: two clicks on the slider, then keys
        for offset in (-0.3 * width, 0.15 * width):
            chain = ActionChains(driver).move_to_element_with_offset(scrubber, int(offset), 0)
            chain.click().perform()
            seen.append(scrubber.get_attribute("value"))
        scrubber.send_keys(Keys.PAGE_UP)  # a tenth of the run on
        for _ in range(3):
            scrubber.send_keys(Keys.ARROW_RIGHT)
        seen.append(scrubber.get_attribute("value"))
        assert len(set(seen)) == 3, seen
        for t in seen:
            driver.execute_script(
                "const s = document.getElementById('scrubber');"
                "s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
                t,
            )
            assert driver.find_element(By.ID, "scrub-time").text == f"t = {float(t):g} s"
            assert _tree_shown(driver) == _inspect_at(log, t)
        # the running parts differ between the three times: the check has teeth
        assert len({_inspect_at(log, t) for t in seen}) == 3

        # a decision's click shows every input and reason, and moves the time to it
        decisions = json.loads(executive("inspect", log, "--json").stdout)
        rows = driver.find_elements(By.CSS_SELECTOR, "#decisions tbody tr")
        assert len(rows) == len(decisions)
        chosen = next(i for i, d in enumerate(decisions) if d["kind"] == "policy" and d["t"] > 100)
        rows[chosen].click()
        shown = _detail(driver, "decision-detail")
        assert set(shown) == set(decisions[chosen])  # every input, each with its value
        for key, value in decisions[chosen].items():
            assert shown[key] == _six_digits(value), key  # numbers to six significant digits
        assert scrubber.get_attribute("value") == f"{decisions[chosen]['t']:g}"
        assert _tree_shown(driver) == _inspect_at(log, f"{decisions[chosen]['t']:g}")

        # filters: by initiator, then by skill too
        from selenium.webdriver.support.ui import Select

        Select(driver.find_element(By.ID, "filter-initiator")).select_by_value("script")
        shown = driver.find_elements(By.CSS_SELECTOR, "#decisions tbody tr")
        scripted = [d for d in decisions if d["initiator"] == "script"]
        assert len(shown) == len(scripted) and 0 < len(scripted) < len(decisions)
        assert all(r.find_elements(By.TAG_NAME, "td")[5].text == "script" for r in shown)
        Select(driver.find_element(By.ID, "filter-skill")).select_by_value("eye.acquire")
        assert driver.find_elements(By.CSS_SELECTOR, "#decisions tbody tr") == []

        # a bar of the timeline: the attempt with its performer, outcome and cause
        failed = driver.execute_script(
            "return DATA.attempts.findIndex(a => a.outcome === 'failure')"
        )
        bar = driver.find_element(By.CSS_SELECTOR, f"#timeline rect.bar[data-attempt='{failed}']")
        ActionChains(driver).move_to_element(bar).click().perform()
        attempts = json.loads(executive("inspect", log, "--attempts", "--json").stdout)
        shown = _detail(driver, "attempt-detail")
        assert shown == {k: _six_digits(v) for k, v in attempts[failed].items()}
        assert attempts[failed]["cause"] and attempts[failed]["performer"] in ("system", "operator")

        # the learning curves of the store's operator are drawn
        with ModelStore(store) as models:
            practised = [
                skill
                for agent, skill in models.skills()
                if inspection.learning_curve(models, "novice", agent, skill).times
            ]
        drawn = driver.find_elements(By.CSS_SELECTOR, "#curves .curve .title")
        assert practised and [d.text for d in drawn] == [f"novice: {s}" for s in practised]
        # every card as wide as the others; round, evenly spaced ticks; the
        # axis's name clear of the title
        cards = driver.find_elements(By.CSS_SELECTOR, "#curves .curve")
        assert len({c.size["width"] for c in cards}) == 1
        for card in cards:
            ticks = [float(t.text) for t in card.find_elements(By.CSS_SELECTOR, "text")
                     if t.get_attribute("text-anchor") == "end"]  # fmt: skip
            steps = {round(b - a, 9) for a, b in itertools.pairwise(ticks)}
            assert len(ticks) >= 3 and len(steps) == 1, ticks
            (step,) = steps
            assert any(abs(step - m * 10 ** e) < 1e-9 for m in (1, 2, 5) for e in range(-3, 5))
            assert all(abs(t / step - round(t / step)) < 1e-9 for t in ticks)
            title = card.find_element(By.CSS_SELECTOR, ".title").rect
            axis = next(t for t in card.find_elements(By.TAG_NAME, "text") if t.text == "time (s)")
            a = axis.rect
            assert a["y"] >= title["y"] + title["height"] or a["x"] + a["width"] <= title["x"]

        timeline = tmp_path / "timeline.png"
        driver.find_element(By.ID, "timeline-box").screenshot(str(timeline))
        assert _has_colour(timeline, SYSTEM_BLUE) and _has_colour(timeline, OPERATOR_ORANGE)
        whole = tmp_path / "report.png"
        driver.execute_script("window.scrollTo(0, 0)")
        driver.save_screenshot(str(whole))
        assert _has_colour(whole, SYSTEM_BLUE)
        if os.environ.get("UPDATE_DOCS_SCREENSHOT"):
            shutil.copy(whole, SCREENSHOT)


def _inspect_world(log: Path, t: str) -> tuple[str, list[tuple[str, str]], dict]:
    """The world's heading and blackboard rows `inspect --at` prints, and its JSON."""
    done = executive("inspect", log, "--at", t)
    assert done.returncode == 0, done.stderr
    heading, *rows = done.stdout.rstrip("\n").split("\n\n")[-1].splitlines()
    board = [(k.strip(), v) for k, v in (row.split(" : ", 1) for row in rows)]
    return heading, board, json.loads(executive("inspect", log, "--at", t, "--json").stdout)


def _world_shown(driver) -> tuple[str, list[tuple[str, str]]]:
    heading = driver.execute_script("return document.getElementById('world-heading').textContent")
    rows = driver.execute_script(
        "return [...document.querySelectorAll('#world-state tbody tr')]"
        ".map(tr => [tr.children[0].textContent, tr.children[1].textContent])"
    )
    return heading, [tuple(r) for r in rows]


def _drawn(driver) -> dict[str, object]:
    """What the scene's drawing shows, by its marks."""
    return driver.execute_script(
        "const s = document.getElementById('scene');"
        "const n = (q) => s.querySelectorAll(q).length;"
        "return {placed: n('rect.beam.placed'), held: n('rect.beam.held'),"
        " beams: n('rect.beam'), braced: n('circle.node.braced'), nodes: n('circle.node'),"
        " targets: n('circle.target'), stuck: n('g.hook.stuck'),"
        " label: s.getAttribute('aria-label'), picture: s.innerHTML,"
        " hidden: document.getElementById('scene-figure').hidden}"
    )


@pytest.mark.slow
def test_in_chromium_the_scrubber_moved_by_keys_shows_the_world_and_its_drawing(
    square_run, tmp_path
):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    log, _, page = square_run
    seen: dict[str, tuple] = {}
    with headless_chromium() as driver:
        _open(driver, page)
        scrubber = driver.find_element(By.ID, "scrubber")
        scrubber.send_keys(Keys.HOME)
        for press in (None, *[Keys.PAGE_UP] * 5):  # a tenth of the run on, each
            if press:
                scrubber.send_keys(press)
            t = scrubber.get_attribute("value")
            heading, rows, as_json = _inspect_world(log, t)
            assert _world_shown(driver) == (heading, rows), t  # what inspect prints
            world, drawn = as_json["world"], _drawn(driver)
            assert not drawn["hidden"] and drawn["beams"] == drawn["nodes"] == 4
            assert drawn["placed"] == len(world["placed"]), t
            assert drawn["held"] == (world["held"] is not None), t
            assert drawn["braced"] == len(world["braced"]), t
            assert drawn["targets"] == len(world["acquired"]), t
            assert drawn["stuck"] == world["crane_stuck"], t
            assert drawn["label"].startswith(f"the scene at t = {float(t):g} s: held ")
            seen[t] = (tuple(rows), drawn["picture"])
        # the times differ, and so do the world and its drawing
        assert len(seen) == 6
        assert len({rows for rows, _ in seen.values()}) >= 4
        assert len({picture for _, picture in seen.values()}) == 6
        shot = tmp_path / "world.png"
        driver.find_element(By.ID, "scene-figure").screenshot(str(shot))
        assert _has_colour(shot, (0x2F, 0x8F, 0x46))  # a placed beam's green

        # a log's text in the drawing is text: a clutter's kind, say
        data = report_data(read_log(str(log)))
        data["world"]["layout"]["clutter"].append(
            {"x": 0.0, "y": 0.0, "a": 0.0, "size": 0.2, "kind": "<img src=x onerror=alert(1)>"}
        )
        odd = tmp_path / "odd.html"
        odd.write_text(render_report(data), encoding="utf-8")
        _open(driver, odd)
        assert driver.execute_script("return document.querySelectorAll('img').length") == 0
        titles = driver.execute_script(
            "return [...document.querySelectorAll('#scene title')].map(t => t.textContent)"
        )
        assert "<img src=x onerror=alert(1)>" in titles

        # a log written before world events: the page says so and draws no scene
        lines = Path(log).read_text().splitlines()
        old = tmp_path / "old.jsonl"
        old.write_text("\n".join(x for x in lines if '"event":"world"' not in x) + "\n")
        old_page = tmp_path / "old.html"
        assert executive("report", old, "-o", old_page).returncode == 0
        _open(driver, old_page)
        heading, rows = _world_shown(driver)
        assert heading == "world at t = 0 s: " + inspection.NO_WORLD and rows == []
        assert _drawn(driver)["hidden"]


@pytest.mark.slow
def test_a_failed_missions_page_names_the_cause(tmp_path):
    from selenium.webdriver.common.by import By

    log, page = tmp_path / "failed.jsonl", tmp_path / "failed.html"
    run = executive("run", SQUARE, "--policy", "autonomous", "--seed", 4, "--log", log)
    assert run.returncode == 1
    assert executive("report", log, "-o", page).returncode == 0
    printed = next(line for line in run.stdout.splitlines() if line.startswith("cause "))
    assert " gave up after 20 attempts" in printed
    with headless_chromium() as driver:
        _open(driver, page)
        cause = driver.find_element(By.ID, "cause").text
    assert cause == printed.replace("cause ", "cause: ", 1)


@pytest.mark.slow
def test_a_log_of_100000_events_stays_usable(tmp_path):
    from selenium.webdriver.common.by import By

    source, log, page = tmp_path / "one.jsonl", tmp_path / "long.jsonl", tmp_path / "long.html"
    assert executive("run", SQUARE, "--log", source).returncode == 0
    assert write_long_log(source, log, 100_000) >= 100_000
    made = executive("report", log, "-o", page)
    assert made.returncode == 0, made.stderr
    contents = read_log(str(log))
    end = contents.events[-1].sim_time
    with headless_chromium() as driver:
        _open(driver, page)
        counted = driver.find_element(By.ID, "decisions-count").text
        assert counted.startswith("300 of ") and len(contents.events) > 100_000
        driver.find_element(By.ID, "decisions-more").click()
        assert driver.find_element(By.ID, "decisions-count").text.startswith("600 of ")
        for t in (f"{end * 0.25:.1f}", f"{end * 0.5:.1f}", f"{end - 1:.1f}"):
            driver.execute_script(
                "const s = document.getElementById('scrubber');"
                "s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
                t,
            )
            expected = inspection.tree_text(contents, inspection.state_at(contents, float(t)))
            assert _tree_shown(driver) == expected
            logged = inspection.world_at(contents, float(t))
            assert logged is not None
            assert _world_shown(driver) == (inspection.world_heading(contents, float(t)),
                                            inspection.world_rows(logged[1]))  # fmt: skip
        bars = driver.execute_script(
            "return document.querySelectorAll('#timeline rect.bar').length"
        )
        assert bars == len(contents.of(inspection.AttemptEvent))


@pytest.mark.slow
def test_in_chromium_a_page_whose_text_holds_a_comment_opener_is_drawn(square_run, tmp_path):
    """The blank page of `<!--` in a string, seen as a person sees it."""
    data = report_data(read_log(str(square_run[0])))
    data["summary"] += " <!-- <script> </script>"
    page = tmp_path / "comment.html"
    page.write_text(render_report(data), encoding="utf-8")
    with headless_chromium() as driver:
        _open(driver, page)
        assert driver.execute_script("return DATA.summary") == data["summary"]


def test_a_log_carries_its_prices_and_world_so_the_page_needs_no_mission_file(tmp_path):
    mission = tmp_path / "m.yaml"
    mission.write_text(Path(SQUARE).read_text(encoding="utf-8").replace(
        "calibration: calibration/square.jsonl",
        f"calibration: {ROOT / 'missions' / 'calibration' / 'square.jsonl'}"), encoding="utf-8")
    log = tmp_path / "run.jsonl"
    assert executive("run", mission, "--log", log).returncode == 0
    header = json.loads(log.read_text().splitlines()[0])
    assert header["prices"]["failure"] == 900.0 and header["prices"]["operator"] == 1.0
    before, after = tmp_path / "before.html", tmp_path / "after.html"
    assert executive("report", log, "-o", before).returncode == 0
    mission.unlink()
    made = executive("report", log, "-o", after)
    assert made.returncode == 0, made.stderr
    assert after.read_bytes() == before.read_bytes()
    assert "cost " in after.read_text(encoding="utf-8")
    # the world's states and the scene's layout, from the log alone
    world = json.loads(re.search(r'id="run-data">(.*?)</script>', after.read_text(), re.S)[1])[
        "world"
    ]
    assert world["note"] is None and world["layout"]["sides"] == 4
    assert len(world["states"]) == sum('"event":"world"' in x for x in log.read_text().splitlines())
    # a log from before headers carried prices still reads (without its cost line)
    lines = log.read_text().splitlines()
    del header["prices"]
    old = tmp_path / "old.jsonl"
    old.write_text("\n".join([json.dumps(header), *lines[1:]]) + "\n", encoding="utf-8")
    assert executive("report", old, "-o", tmp_path / "old.html").returncode == 0


def test_in_chromium_a_lookahead_run_reads_as_inspect_shows_it_by_keys_and_at_420_px(tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    log, page = tmp_path / "run.jsonl", tmp_path / "run.html"
    ran = executive("run", SQUARE, "--policy", "lookahead", "--log", log, "--seed", "3")
    assert ran.returncode == 0, ran.stderr
    assert executive("report", log, "-o", page).returncode == 0
    decisions = json.loads(executive("inspect", log, "--json").stdout)
    with headless_chromium() as driver:
        _open(driver, page)
        heads = [th.text for th in driver.find_elements(By.CSS_SELECTOR, "#decisions thead th")]
        titles = [title for title, *_ in inspection.LOOKAHEAD_COLUMNS]
        assert heads[-len(titles) - 1 : -1] == titles  # the terms, then the reason
        # a person tabs to the first lookahead decision's row and presses Enter
        rows = driver.find_elements(By.CSS_SELECTOR, "#decisions tbody tr")
        chosen = next(i for i, d in enumerate(decisions) if d["lookahead"] is not None)
        first = driver.find_element(By.ID, "filter-initiator")
        first.send_keys(Keys.TAB)  # from the last filter into the table: tabbing row by row
        for _ in range(chosen):
            driver.switch_to.active_element.send_keys(Keys.TAB)
        assert driver.switch_to.active_element == rows[chosen]
        driver.switch_to.active_element.send_keys(Keys.ENTER)
        assert "selected" in rows[chosen].get_attribute("class")
        cells = [td.text for td in rows[chosen].find_elements(By.TAG_NAME, "td")]
        terms = decisions[chosen]["lookahead"]
        for (title, term, _, digits), cell in zip(inspection.LOOKAHEAD_COLUMNS,
                                                  cells[-len(titles) - 1 : -1], strict=True):
            assert cell == f"{terms[term]:.{digits}f}", title  # fmt: skip
        # the terms are a table of their own, no "[object Object]", no float tails
        panel = driver.find_element(By.ID, "decision-detail")
        assert "[object Object]" not in panel.text
        nested = panel.find_elements(By.CSS_SELECTOR, "table.nested tr")
        assert [r.find_elements(By.TAG_NAME, "td")[0].text for r in nested] == list(terms)
        numbers = re.findall(r"(?<![\w.])\d+\.\d+(?![\w.])", panel.text)
        assert numbers and all(len(n.replace(".", "").lstrip("0")) <= 6 for n in numbers)
        # at 420 px the two panels stack: the selected decision is not clipped off screen
        driver.set_window_size(420, 900)
        box = driver.execute_script(
            "const r = document.getElementById('decision-detail').getBoundingClientRect();"
            "return [r.left, r.right, document.documentElement.clientWidth];"
        )
        assert box[0] >= 0 and box[1] <= box[2] + 1, box


AXE = "axe_selenium_python"  # ships axe-core's axe.min.js (MPL-2.0)


def _axe_violations(driver) -> list[dict]:
    """axe-core's violations on the page as it is now (its rules run in the
    page, with the file injected from the installed package)."""
    from importlib import resources

    script = resources.files(AXE).joinpath("node_modules/axe-core/axe.min.js").read_text()
    driver.execute_script(script)
    result = driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "axe.run(document, {resultTypes: ['violations']}).then(r => done(r.violations),"
        " e => done({error: String(e)}));"
    )
    assert not isinstance(result, dict), result
    return result


@pytest.mark.parametrize("width", [1400, 420])
def test_in_chromium_the_report_has_no_serious_accessibility_violation(square_run, width, tmp_path):
    _, _, page = square_run
    with headless_chromium() as driver:
        driver.set_window_size(width, 1000)
        _open(driver, page)
        violations = _axe_violations(driver)
        bad = [(v["id"], v["impact"], v["help"], len(v["nodes"])) for v in violations
               if v["impact"] in ("critical", "serious")]  # fmt: skip
        assert bad == [], bad
        shot = tmp_path / f"report-{width}.png"
        driver.execute_script("window.scrollTo(0, 0)")  # axe's checks scroll the page
        driver.save_screenshot(str(shot))
        assert _has_colour(shot, SYSTEM_BLUE)
        if os.environ.get("UPDATE_DOCS_SCREENSHOT") and width == 420:
            # docs/report.png is the 1400 px page (the scrubber's test takes it)
            shutil.copy(shot, ROOT / "docs" / "report-420.png")
