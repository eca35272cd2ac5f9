"""The study page in headless Chromium as a participant uses it: consent, clips whose ranks
open only once they have played to their end, the on-screen order and watch times stored, a
completion code; and an attention check that leaves out whoever ranks the broken clip first."""

import json
import time

import pytest
from typer.testing import CliRunner

from sandbox.bench.browser import CHROMIUM, Browser, click, text
from sandbox.cli.study import study_app
from sandbox.service.server import serving
from sandbox.study import ResponseStore, Study
from sandbox.study.app import create_study_app
from sandbox.study.results import analyse

pytestmark = [
    pytest.mark.slow,
    pytest.mark.browser,
    pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed"),
]
SECONDS = 3.0


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "s"
    args = ["create", "--scenarios", "a_three_way_retake", "--agents", "rulemove,gamebot"]
    args += ["--out", str(out), "--window", str(SECONDS), "--attention-checks", "1"]
    result = CliRunner().invoke(study_app, args)
    assert result.exit_code == 0, result.output
    return out


def wait_for(condition, timeout: float, every: float = 0.5):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if value := condition():
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout} s")


def test_watch_rule_order_completion_and_attention_check(study_dir, tmp_path):
    study = Study.load(study_dir)
    store = ResponseStore(study_dir / "responses.sqlite")
    token, attentive = store.invite(2)
    browser = Browser()
    try:
        with serving(create_study_app(study_dir)) as base:
            browser.goto(f"{base}/", settle=2)
            assert "invitation link" in text(browser, "#message")
            browser.goto(f"{base}/?token={token}", settle=2)
            assert "voluntary" in text(browser, "#consent-text")
            click(browser, "#agree")  # the experience question is not answered yet
            time.sleep(0.5)
            assert "experience question" in text(browser, "#message")
            click(browser, "input[name=experience][value=none]")
            click(browser, "#agree")
            wait_for(
                lambda: browser.js("document.querySelectorAll('#clips iframe').length") == 3, 10
            )
            assert browser.js(
                "[...document.querySelectorAll('#clips select')].every(s => s.disabled)"
            )
            assert browser.js("document.querySelector('#submit').disabled")
            assert "Scenario 1 of 1" in text(browser, "#progress-text")
            browser.screenshot(tmp_path / "loading.png")
            # the ranks open once every clip has played to its end (viser's software-GL start-up
            # takes most of this)
            wait_for(lambda: browser.js(
                "[...document.querySelectorAll('#clips select')].every(s => !s.disabled)"
            ), 150)  # fmt: skip
            statuses = browser.js(
                "[...document.querySelectorAll('.watch')].map(s => s.textContent)"
            )
            assert statuses == ["watched ✓"] * 3
            browser.screenshot(tmp_path / "watched.png")
            shown = browser.js(
                "[...document.querySelectorAll('#clips select')].map(s => s.dataset.clip)"
            )
            broken = study.attention["a_three_way_retake"]
            ranks = {broken: 1, **{c: k + 2 for k, c in enumerate(c for c in shown if c != broken)}}
            for clip, rank in ranks.items():  # the broken clip ranked most human-like
                browser.js(
                    f"(() => {{ const s = document.querySelector('select[data-clip=\"{clip}\"]');"
                    f" s.value = '{rank}'; s.dispatchEvent(new Event('change')); }})()"
                )
            click(browser, "#submit")
            code = wait_for(lambda: browser.js("document.querySelector('#code').textContent"), 10)
            assert len(code) == 8 and not browser.js("document.querySelector('#finished').hidden")
            browser.goto(f"{base}/?token={token}", settle=2)  # a reload shows the code again
            assert text(browser, "#code") == code
    finally:
        browser.close()
    (stored,) = store.all()
    assert stored["shown"] == shown and stored["ranking"][0] == broken
    assert all(w["ended"] and w["seconds"] >= 0.9 * SECONDS for w in stored["watch"].values())
    assert stored["experience"] == "none"
    # an attentive participant (through the store), then the analysis leaves the first out
    store.consent(attentive, True, "over 1,000")
    clips = [c for c in shown if c != broken]
    store.add(attentive, "a_three_way_retake", [*clips, broken], shown, stored["watch"])
    doc = analyse(study, store.all())
    assert doc["participants"] == 1 and doc["excluded_inattentive"] == 1
    assert json.dumps(doc).count("attention-check") == 0
