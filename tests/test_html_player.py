"""The HTML player in a real browser (headless Chromium): stepping shows the trace's steps, links
open a step, predict mode grades clicks, nothing is fetched, and a step looks like its PNG export."""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from selenium.webdriver.common.by import By
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

from html_browser import open_page, press, requests, shown, start_browser
from lessons.loader import find_lesson
from lessons.runner import LessonRun, run_lesson
from viz.drawlist.items import draw_list
from viz.export.frames import lesson_frames
from viz.html import write_html

#: bsp-example-3 and one lesson of every structure: (lesson, the query exported, or None for all).
LESSONS = [("bsp-example-3", None), ("naive-loop", None), ("bvh-ordering", None), ("uniform-grid", None),
           ("quadtree", 2), ("kd-tree", None)]


@pytest.fixture(scope="module")
def browser():
    driver = start_browser()
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> dict[str, tuple[Path, LessonRun, int | None]]:
    """Each lesson's page, exported once for the module."""
    out = tmp_path_factory.mktemp("html")
    made = {}
    for lesson, query in LESSONS:
        run = run_lesson(find_lesson(lesson))
        [path] = write_html(run, out, query=query, progress=False)
        made[lesson] = (path, run, query)
    return made


def svg_states(svg: str) -> dict[str, str]:
    """``id -> data-state`` of an SVG file's elements (what ``--format svg`` writes)."""
    return dict(re.findall(r'<g id="([^"]+)"[^>]*?\sdata-state="([^"]+)"', svg))


def exported_svg_states(run: LessonRun, query: int, step: int, tmp: Path) -> dict[str, str]:
    """The states in the ``--format svg`` file of key step ``step`` of query ``query``."""
    from viz.vector import render_svg

    [frame] = lesson_frames(run, steps=str(step), query=query)
    path = render_svg(frame.drawlist, tmp / f"q{query}-{step}.svg")
    return svg_states(path.read_text(encoding="utf-8"))


@pytest.mark.parametrize("lesson", [name for name, _ in LESSONS])
def test_right_shows_each_key_step_and_left_goes_back(browser, pages, lesson, tmp_path):
    path, run, only = pages[lesson]
    query = run.queries[(only or 1) - 1]
    keys = query.trace.key_steps
    first = 0 if keys[0] is not None else 1
    open_page(browser, path)
    last = len(keys) - 1
    checked_states = {first + 1, (first + last) // 2, last}
    for step in range(first, last + 1):
        if step > first:
            press(browser, Keys.ARROW_RIGHT)
        page = shown(browser)
        event = query.trace.events[keys[step]]
        dl = draw_list(run.scene, query.structure_of(run), query.trace, keys[step])
        assert page["narration"] == event.narration == page["live"], (lesson, step)
        assert page["svgNarration"].startswith(event.narration[:20]), (lesson, step)
        assert page["current"] == ([f"code-line-{dl.code_line}"] if dl.code_line else []), (lesson, step)
        assert page["hash"] == f"#q={query.number}&step={step}"
        if step in checked_states:
            assert page["states"] == exported_svg_states(run, query.number, step, tmp_path), (lesson, step)
    press(browser, Keys.ARROW_RIGHT)              # past the end: stays on the last step
    assert shown(browser)["hash"] == f"#q={query.number}&step={last}"
    press(browser, Keys.ARROW_LEFT)
    back = shown(browser)
    assert back["narration"] == query.trace.events[keys[last - 1]].narration
    assert back["hash"] == f"#q={query.number}&step={last - 1}"
    press(browser, Keys.HOME)
    assert shown(browser)["hash"] == f"#q={query.number}&step={first}"
    press(browser, Keys.END)
    assert shown(browser)["narration"] == query.trace.events[keys[last]].narration


def test_a_link_opens_its_query_and_step_and_follows_the_stepping(browser, pages):
    path, run, _ = pages["kd-tree"]
    query = run.queries[1]
    keys = query.trace.key_steps
    open_page(browser, path, "q=2&step=3")
    page = shown(browser)
    assert page["narration"] == query.trace.events[keys[3]].narration
    assert browser.find_element(By.ID, "rv-query").get_attribute("value") == "1"   # the second query
    press(browser, Keys.PAGE_DOWN)
    assert shown(browser)["hash"] == "#q=2&step=4"
    press(browser, " ")                            # Space is "next" too
    assert shown(browser)["hash"] == "#q=2&step=5"
    press(browser, Keys.PAGE_UP)
    assert browser.current_url.endswith("#q=2&step=4")
    browser.execute_script("location.hash = '#q=1&step=2'")   # a link followed inside the page
    page = shown(browser)
    assert page["narration"] == run.queries[0].trace.events[run.queries[0].trace.key_steps[2]].narration


def test_every_step_mode_shows_the_bookkeeping_steps(browser, pages):
    path, run, _ = pages["bsp-example-3"]
    trace = run.queries[0].trace
    open_page(browser, path, "q=1&step=1")
    browser.find_element(By.ID, "rv-keyonly").click()          # every step, from the same event
    page = shown(browser)
    assert page["hash"] == f"#q=1&step={trace.key_steps[1]}&all"
    assert page["stepno"] == f"step {trace.key_steps[1]} / {len(trace.events) - 1}"
    press(browser, Keys.ARROW_RIGHT)
    assert shown(browser)["narration"] == trace.events[trace.key_steps[1] + 1].narration
    open_page(browser, path, "q=1&step=1&all")                  # the address keeps the mode
    assert shown(browser)["narration"] == trace.events[1].narration
    assert not browser.find_element(By.ID, "rv-keyonly").is_selected()


def test_buttons_scrub_bar_blank_and_help(browser, pages):
    path, run, _ = pages["bsp-example-3"]
    keys = run.queries[0].trace.key_steps
    open_page(browser, path)
    browser.find_element(By.ID, "rv-next").click()
    browser.find_element(By.ID, "rv-next").click()
    assert shown(browser)["hash"] == "#q=1&step=2"
    browser.find_element(By.ID, "rv-prev").click()
    assert shown(browser)["hash"] == "#q=1&step=1"
    browser.find_element(By.ID, "rv-last").click()
    assert shown(browser)["hash"] == f"#q=1&step={len(keys) - 1}"
    browser.execute_script("const s = document.getElementById('rv-scrub'); s.value = 5;"
                           "s.dispatchEvent(new Event('input'));")
    assert shown(browser)["narration"] == run.queries[0].trace.events[keys[5]].narration
    press(browser, "b")
    assert browser.find_element(By.ID, "rv-blank").is_displayed()
    press(browser, Keys.ARROW_RIGHT)               # any key brings the screen back, and does nothing else
    assert not browser.find_element(By.ID, "rv-blank").is_displayed()
    assert shown(browser)["hash"] == "#q=1&step=5"
    press(browser, "h")
    assert browser.find_element(By.ID, "rv-help").is_displayed()
    press(browser, Keys.ESCAPE)
    assert not browser.find_element(By.ID, "rv-help").is_displayed()
    browser.find_element(By.ID, "rv-textbtn").click()           # the step as selectable text
    assert browser.find_element(By.ID, "rv-text").is_displayed()
    assert browser.find_element(By.CSS_SELECTOR, "#rv-code li[aria-current]").text.strip()
    press(browser, "f")                            # fullscreen, and back
    full = "return !!document.fullscreenElement"
    WebDriverWait(browser, 5).until(lambda driver: driver.execute_script(full))
    press(browser, "f")
    WebDriverWait(browser, 5).until(lambda driver: not driver.execute_script(full))
    press(browser, "p")                            # Predict on (as the viewer's P), from the first step
    assert browser.find_element(By.ID, "rv-predict").is_selected()
    assert shown(browser)["hash"] == "#q=1&step=0&predict"
    press(browser, "p")
    assert not browser.find_element(By.ID, "rv-predict").is_selected()


def test_play_steps_on_by_itself(browser, pages):
    path, _, _ = pages["naive-loop"]
    open_page(browser, path)
    browser.execute_script("document.getElementById('rv-speed').value = '4';"
                           "document.getElementById('rv-speed').dispatchEvent(new Event('change'));")
    browser.find_element(By.ID, "rv-play").click()
    WebDriverWait(browser, 10).until(lambda driver: shown(driver)["hash"] not in ("#q=1&step=0", ""))
    # 4x: a step each 0.3 s


def _prompt(browser) -> str:
    return browser.find_element(By.ID, "rv-quiz-prompt").text


def _feedback(browser) -> tuple[str, list[str]]:
    element = browser.find_element(By.ID, "rv-quiz-feedback")
    return element.text, element.get_attribute("class").split()


def _choose(browser, question: dict, choice: str) -> bool:
    """Answer ``choice``: a click on its element in the picture where it has one, else on its button;
    True where it was a click in the picture."""
    target = question["targets"].get(choice)
    if target:   # a real click at the middle of the element's box (a segment's box has no width)
        x, y = browser.execute_script("const r = document.querySelector(`#rv-frame svg [id='${arguments[0]}']`)"
                                      ".getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2];",
                                      target)
        actions = ActionBuilder(browser)
        actions.pointer_action.move_to_location(round(x), round(y)).click()
        actions.perform()
        return True
    browser.find_element(By.CSS_SELECTOR, f'#rv-quiz-choices button[data-choice="{choice}"]').click()
    return False


def _to_question(browser, questions: list[dict], index: int, choose=lambda q: q["answer"]) -> None:
    """Step on in predict mode, answering questions before ``index`` with ``choose``, up to question ``index``."""
    asked = 0
    for _ in range(500):
        if _prompt(browser):
            if asked == index:
                return
            _choose(browser, questions[asked], choose(questions[asked]))
            asked += 1
        else:
            press(browser, Keys.ARROW_RIGHT)
    raise AssertionError(f"question {index} was never asked")


def test_predict_hides_the_step_until_it_is_answered(browser, pages):
    from viz.html import questions_of

    path, run, _ = pages["bsp-example-3"]
    questions = questions_of(run, 1)
    keys = run.queries[0].trace.key_steps
    open_page(browser, path, "predict")
    before = shown(browser)
    _to_question(browser, questions, 0)
    assert _prompt(browser) == questions[0]["prompt"]
    assert shown(browser)["narration"] == before["narration"] and shown(browser)["hash"] == before["hash"]
    press(browser, Keys.ARROW_RIGHT)               # no peeking: Right does not skip the question
    press(browser, Keys.END)
    assert shown(browser)["hash"] == before["hash"]
    press(browser, "1")                            # a key answers too (choice 1)
    assert _feedback(browser)[0]
    step = questions[0]["step"]
    if questions[1]["step"] != step:
        assert shown(browser)["narration"] == run.queries[0].trace.events[keys[step]].narration


def test_predict_grades_a_right_and_a_wrong_click(browser, pages):
    from viz.html import questions_of

    path, run, _ = pages["bsp-example-3"]
    questions = questions_of(run, 1)
    keys = run.queries[0].trace.key_steps
    k, question = next((k, q) for k, q in enumerate(questions) if len(q["targets"]) > 1)
    wrong = next(c for c in question["targets"] if c != question["answer"])
    for choice in (question["answer"], wrong):
        open_page(browser, path, "predict")
        _to_question(browser, questions, k)
        assert _prompt(browser) == question["prompt"]
        assert _choose(browser, question, choice)
        text, classes = _feedback(browser)
        if choice == question["answer"]:
            assert "right" in classes
        else:                                      # the right answer, with the narration and pseudocode line
            assert "wrong" in classes and f"the answer is {question['answer']}" in text
            assert question["reason"] in text
            if question["line"]:
                assert f"line {question['line']}" in text
        if k + 1 == len(questions) or questions[k + 1]["step"] != question["step"]:
            assert shown(browser)["narration"] == run.queries[0].trace.events[keys[question["step"]]].narration


def test_predict_a_click_in_the_tree_answers(browser, pages):
    from viz.html import questions_of

    path, run, _ = pages["bvh-ordering"]
    questions = questions_of(run, 1)
    k, question = next((k, q) for k, q in enumerate(questions) if q["tree"])
    open_page(browser, path, "predict")
    _to_question(browser, questions, k)
    node = question["tree"][question["answer"]]
    _choose(browser, {"targets": {question["answer"]: node}}, question["answer"])   # the tree's node
    assert "right" in _feedback(browser)[1]


def test_predict_scores_every_question_at_the_end(browser, pages):
    from viz.html import questions_of

    path, run, _ = pages["bsp-example-3"]
    questions = questions_of(run, 1)
    open_page(browser, path, "predict")
    wrong_ones = {k for k in range(len(questions)) if k % 3 == 1}
    pick = {id(q): (next(c for c in q["choices"] if c != q["answer"]) if k in wrong_ones else q["answer"])
            for k, q in enumerate(questions)}
    asked = 0
    for _ in range(500):
        if _prompt(browser):
            _choose(browser, questions[asked], pick[id(questions[asked])])
            asked += 1
        elif shown(browser)["hash"] == f"#q=1&step={len(run.queries[0].trace.key_steps) - 1}&predict":
            break
        else:
            press(browser, Keys.ARROW_RIGHT)
    assert asked == len(questions)
    right = len(questions) - len(wrong_ones)
    assert browser.find_element(By.ID, "rv-quiz-score").text == f"Score: {right}/{len(questions)}"


def test_nothing_is_fetched(browser, pages):
    for lesson, (path, _, _) in pages.items():
        text = path.read_text(encoding="utf-8")
        assert "http:" not in text and "https:" not in text, lesson
        assert not re.search(r"""(src|href)\s*=\s*["']?\s*(//|(?!data:)[a-z][a-z0-9+.-]*:)""", text, re.I), lesson
        assert "@import" not in text and "<link" not in text, lesson
        requests(browser)                          # (empty the log)
        open_page(browser, path)
        press(browser, Keys.ARROW_RIGHT, 2)
        sent = requests(browser)
        assert sent, "the log records the page itself"
        outside = [url for url in sent if not url.startswith(("file://", "data:", "about:"))]
        assert outside == [], (lesson, outside)


def _mean_difference(a: Image.Image, b: Image.Image) -> float:
    small = (192, 108)
    x = np.asarray(a.convert("L").resize(small, Image.Resampling.BOX), dtype=float)
    y = np.asarray(b.convert("L").resize(small, Image.Resampling.BOX), dtype=float)
    return float(np.mean(np.abs(x - y))) / 255


def test_a_step_looks_like_its_png_export(browser, pages, tmp_path):
    from viz.gl import FrameRenderer

    path, run, _ = pages["bsp-example-3"]
    open_page(browser, path, "q=1&step=5")
    shot = Image.open(io.BytesIO(browser.find_element(By.CSS_SELECTOR, "#rv-frame svg").screenshot_as_png))
    renderer = FrameRenderer()
    same, other = (renderer.render(lesson_frames(run, steps=str(k))[0].drawlist, size=(1920, 1080))
                   for k in (5, 11))
    assert _mean_difference(shot, same) < 0.03
    assert _mean_difference(shot, same) < _mean_difference(shot, other)


def test_a_3d_lesson_shows_png_frames_and_live_text(browser, tmp_path):
    run = run_lesson(find_lesson("ray-triangle"))
    [path] = write_html(run, tmp_path, progress=False, size=(960, 540))
    open_page(browser, path)
    query = run.queries[0]
    keys = query.trace.key_steps
    first = 0 if keys[0] is not None else 1
    press(browser, Keys.ARROW_RIGHT)
    page = shown(browser)
    dl = draw_list(run.scene, run.structure, query.trace, keys[first + 1])
    assert page["image"] and page["narration"] == query.trace.events[keys[first + 1]].narration
    assert page["textLine"] == (f"rv-code-line-{dl.code_line}" if dl.code_line else None)
    image = browser.find_element(By.CSS_SELECTOR, "#rv-frame img")
    assert image.get_attribute("alt") == page["narration"]
    assert browser.execute_script("return arguments[0].naturalWidth", image) == 960
    browser.find_element(By.ID, "rv-query").send_keys(Keys.ARROW_DOWN)   # the query chooser
    assert shown(browser)["hash"].startswith("#q=2&step=")
