"""The notebook player: a notebook executed headless (nbclient) shows the same player page, and it
works in its iframe in a real browser (opened at the step and in the mode the cell asked for)."""

from __future__ import annotations

import html
import re
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from html_browser import press, start_browser, wait_ready
from lessons.loader import find_lesson
from lessons.runner import run_lesson
from viz.html import lesson_page
from viz.notebook import Player

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def executed() -> dict:
    """A two-cell notebook, run headless: a lesson id at query 1 step 3, and a lesson file in predict mode."""
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [
        nbformat.v4.new_code_cell(f"import sys; sys.path.insert(0, {str(ROOT)!r})\n"
                                  "from viz.notebook import Player\n"
                                  "Player('bsp-example-3', query=1, step=3)"),
        nbformat.v4.new_code_cell(f"Player({str(ROOT / 'lessons' / 'naive-loop.toml')!r}, predict=True)"),
    ]
    NotebookClient(notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    return notebook


def _srcdoc(output_html: str) -> str:
    match = re.search(r'srcdoc="([^"]*)"', output_html)
    assert match, "the cell shows an iframe with the page"
    return html.unescape(match.group(1))


def test_the_notebook_shows_the_same_player_page(executed):
    first = executed.cells[0].outputs
    assert sys.executable  # (the kernel is this interpreter's ipykernel)
    [shown] = [o for o in first if o.get("output_type") == "execute_result"]
    page = _srcdoc(shown["data"]["text/html"])
    expected = lesson_page(run_lesson(find_lesson("bsp-example-3")), start="q=1&step=3")
    assert page == expected
    exported_without_start = lesson_page(run_lesson(find_lesson("bsp-example-3")))
    assert page.replace('"start": "q=1&step=3"', '"start": ""') == exported_without_start


def test_the_player_works_in_the_notebooks_iframe(executed, tmp_path):
    out = tmp_path / "notebook.html"
    outputs = [o["data"]["text/html"] for cell in executed.cells for o in cell.outputs
               if o.get("output_type") == "execute_result"]
    out.write_text("<!DOCTYPE html><html><body>" + "".join(outputs) + "</body></html>", encoding="utf-8")
    run = run_lesson(find_lesson("bsp-example-3"))
    keys = run.queries[0].trace.key_steps
    browser = start_browser()
    try:
        browser.get(out.as_uri())
        frames = browser.find_elements(By.CSS_SELECTOR, "iframe.rayviz-player")
        assert len(frames) == 2
        browser.switch_to.frame(frames[0])
        wait_ready(browser)
        narration = lambda: browser.find_element(By.ID, "rv-narration").get_attribute("textContent")  # noqa: E731
        assert narration() == run.queries[0].trace.events[keys[3]].narration      # step=3
        browser.find_element(By.ID, "rv-next").click()
        browser.find_element(By.TAG_NAME, "body").click()
        press(browser, Keys.ARROW_RIGHT)                                            # keys work in the iframe
        assert narration() == run.queries[0].trace.events[keys[5]].narration
        browser.switch_to.default_content()
        browser.switch_to.frame(frames[1])
        wait_ready(browser)
        assert browser.find_element(By.ID, "rv-predict").is_selected()              # predict=True
        browser.find_element(By.ID, "rv-next").click()
        assert browser.find_element(By.ID, "rv-quiz-prompt").text                   # its first question
    finally:
        browser.quit()


def test_player_arguments_are_checked():
    with pytest.raises(ValueError, match="query: lesson bsp-example-3 has queries 1 to 1"):
        Player("bsp-example-3", query=2)
    with pytest.raises(ValueError, match="step"):
        Player("bsp-example-3", step=-1)
    assert Player("kd-tree", query=2, step=4, predict=True).start == "q=2&step=4&predict"
