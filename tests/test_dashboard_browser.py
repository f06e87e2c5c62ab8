"""The dashboard in a real browser: Debian's headless Chromium (tests/browser.py) on the page of
`tcm record --dashboard` during a virtual heat-up, and on `tcm view` of a capture whose device
strings are HTML. Screenshots go to build/test-artefacts/. Deadlines are generous: a loaded
machine may take tens of seconds to start Chromium and run BokehJS."""
import subprocess

import pytest

from host.tdms.reader import markers
from tests import browser
from tests.host_helpers import ROOT, TCM
from tests.test_dashboard import HOSTILE, HOSTILE_BOARD, HOSTILE_LOG, hostile_capture, record_capture

DEADLINE_S = 180.0
ARTEFACTS = ROOT / "build" / "test-artefacts"
MARKER = "HVAC to 22 °C <b>fan auto</b>"

# In-page steps: each waits inside the page (a WebDriver round trip waits for the page's main
# thread, which draws ten live plots; one script per step keeps them few). `until(f)` polls f.
STEP = """
const done = arguments[arguments.length - 1];
const until = (f, what) => new Promise((ok, fail) => {
  const end = Date.now() + %d;
  const look = () => { let v = null; try { v = f(); } catch (e) {} if (v) ok(v);
                       else if (Date.now() > end) fail(what); else setTimeout(look, 200); };
  look(); });
const model = (name) => Bokeh.documents.length ? Bokeh.documents[0].get_model_by_name(name) : null;
function* views(v) { yield v; for (const c of (v.child_views ?? [])) yield* views(c); }
const view = (name) => { for (const root of Object.values(Bokeh.index)) for (const v of views(root))
                           if (v.model.name === name) return v; return null; };
const pmv = () => { const m = /<span id='pmv'>(-?[0-9.]+)<\\/span> \\(model (-?[0-9.]+)\\)/.exec(model('readout').text);
                    return m ? m[1] + ' ' + m[2] : null; };
(async () => { %s })().then(done, (what) => done('not reached: ' + what));
"""
SHOWN = """
const first = await until(pmv, 'a PMV value');
const changed = await until(() => pmv() !== first && pmv(), 'a new PMV value');
const marks = await until(() => model('body_map_sensors').data_source.data.x.length, 'the body map');
return [first, changed, marks];
"""
MARK = """
const box = (await until(() => view('marker_text'), 'the marker box')).input_el;
box.focus(); box.value = arguments[0];
box.dispatchEvent(new Event('input')); box.dispatchEvent(new Event('change'));
await until(() => model('marker_text').value === arguments[0], 'the typed marker');
view('marker_button').button_el.click();
return await until(() => Array.from(model('trend_pmv').renderers.filter(r => r.data_source.data.text)
                   .flatMap(r => Array.from(r.data_source.data.text))).includes(arguments[0]) && 'drawn',
                   'the marker drawn from the file');
"""

# a click on a legend entry (BokehJS listens for pointerdown) hides its line, through the server
HIDE = """
const fig = await until(() => model('trend_ta'), 'the air temperature plot');
const legend = fig.right.find((m) => m.items !== undefined);
const entry = await until(() => view('trend_ta').views.find_one(legend).entries.find((e) => e.label === arguments[0]),
                          'the legend entry');
entry.el.dispatchEvent(new PointerEvent('pointerdown', {bubbles: true}));
return await until(() => fig.renderers.filter((r) => (r.data_source.name ?? '').startsWith('source_') && !r.visible)
                   .map((r) => r.glyph.y.field).join(), 'the line hidden');
"""


def step(driver, body: str, *args):
    """Run an in-page step (STEP) and return its value; fail with what was not reached."""
    got = driver.execute_async_script(STEP % (DEADLINE_S * 1000, body), *args)
    assert not (isinstance(got, str) and got.startswith("not reached")), got
    return got


# every text and element of the page, shadow roots included
PAGE_TEXT = """
function* all(root) { for (const e of root.querySelectorAll('*')) { yield e; if (e.shadowRoot) yield* all(e.shadowRoot); } }
let text = '', injected = 0;
for (const e of all(document)) {
  if (e.shadowRoot) for (const n of e.shadowRoot.childNodes) if (n.nodeType === 3) text += n.textContent;
  for (const n of e.childNodes) if (n.nodeType === 3) text += n.textContent + '\\n';
  if (e.tagName === 'IMG' || (e.tagName === 'B' && e.hasAttribute('onmouseover'))) injected++;
}
return [text, injected, window.pwned === undefined];
"""


@pytest.fixture()
def chromium(tmp_path):
    browser.need_chromium()
    driver = browser.chromium(tmp_path / "profile")
    driver.set_script_timeout(DEADLINE_S + 30)
    driver.set_page_load_timeout(DEADLINE_S)
    yield driver
    driver.quit()


def local_resources(driver, origin: str) -> list:
    names = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    return [n for n in names if not n.startswith(origin)]


@pytest.mark.long
def test_the_dashboard_of_a_heatup_recording(chromium, tmp_path):
    """PMV appears and changes, 40 sensor marks, a marker typed in the page lands in the TDMS
    file, a click on a legend entry hides its line, nothing from elsewhere, no console error;
    screenshots at two times."""
    out = tmp_path / "heatup.tdms"
    p = subprocess.Popen([str(TCM), "record", "--port", "sim://heatup?speed=10", "--out", str(out),
                          "--duration", "3600", "--no-live", "--dashboard"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
    try:
        url = p.stdout.readline().split()[-1]
        chromium.get(url)
        first, changed, marks = step(chromium, SHOWN)
        assert first != changed and marks == 40
        ARTEFACTS.mkdir(parents=True, exist_ok=True)
        chromium.save_screenshot(str(ARTEFACTS / "dashboard-1-heatup.png"))
        step(chromium, MARK, MARKER)  # typed as a user's input events, then the button clicked
        chromium.save_screenshot(str(ARTEFACTS / "dashboard-2-marker.png"))
        assert step(chromium, HIDE, "Forehead") == "c0"  # the first air temperature channel
        origin = url.rstrip("/")
        assert local_resources(chromium, origin) == []
        assert browser.severe_console_lines(chromium) == []
    finally:
        p.terminate()
        _, err = p.communicate(timeout=DEADLINE_S)
    assert p.returncode == 0, err
    assert [text for _, text in markers(out)] == [MARKER]


def test_device_strings_render_as_text(chromium, tmp_path):
    """Channel names, board and log lines that are HTML show as their characters; nothing of
    them becomes an element or runs."""
    hostile_capture(tmp_path / "hostile.raw")
    record_capture(tmp_path / "hostile.raw", tmp_path / "hostile.tdms")
    p = subprocess.Popen([str(TCM), "view", str(tmp_path / "hostile.tdms")], stdout=subprocess.PIPE, text=True)
    try:
        url = p.stdout.readline().split()[-4]
        chromium.get(url)
        step(chromium, "return await until(() => model('device_log').text, 'the page');")
        text, injected, clean = browser.wait_for(
            lambda: (lambda r: r if HOSTILE_LOG in r[0] else None)(chromium.execute_script(PAGE_TEXT)),
            DEADLINE_S, what="the log line shown")
        assert HOSTILE_BOARD in text and injected == 0 and clean
        names = chromium.execute_script(
            "return Array.from(Bokeh.documents[0].get_model_by_name('body_map_sensors').data_source.data.name)")
        assert HOSTILE[0] in names and HOSTILE[16] in names
        assert browser.severe_console_lines(chromium) == []
    finally:
        p.terminate()
        p.wait(DEADLINE_S)
