"""End-to-end: at 1280 x 800 no page cuts off what a user reads.

Every page is opened in headless Chromium at a 1280 px wide window (a classroom
laptop), Evolve, Compare, Illuminate and Adapt after a short run, and checked for:

* metrics and buttons: a label or value whose text is wider than its box (Streamlit
  ends it with "…"): ``scrollWidth > clientWidth`` on every element inside them;
* tables (glide-data-grid, drawn on a canvas): columns wider than the frame (the
  table scrolls sideways and hides columns), and cells or headers whose text is wider
  than their column, read from the canvases' pixels (cells, and the header drawn on
  its own canvas on top): column edges are the grid's border lines, and text that
  does not fit is clipped at the edge, so it shows up in the cell's padding (the grid's accessible text holds the raw values, not the
  formatted ones, so measuring that text would be wrong);
* dropdowns (select boxes, multiselects): a label, or the value or placeholder shown, cut off;
* legends: a plotly legend over its plot's data area or outside the figure, and a 3-D view's
  colour key over its canvas;
* the Pose page's 3-D view: wholly in sight when the page opens (the first thing a student moves
  a slider for).
"""

from __future__ import annotations

import pytest

from test_app_browser import VIEWER, open_page, run_comparison, run_illumination, set_number, wait_idle

pytestmark = pytest.mark.browser

LAPTOP = {"width": 1280, "height": 800}

CUT_OFF = r"""() => {
  const found = [];
  const name = el => (el.innerText || '').trim().replace(/\s+/g, ' ').slice(0, 60);
  for (const box of document.querySelectorAll('[data-testid="stMetric"]')) {
    for (const part of box.querySelectorAll('[data-testid="stMetricLabel"], [data-testid="stMetricValue"]')) {
      for (const el of [part, ...part.querySelectorAll('*')]) {
        if (el.clientWidth > 0 && el.scrollWidth > el.clientWidth + 1) {
          found.push(`metric ${part.dataset.testid.slice(8).toLowerCase()} "${name(el)}" needs ` +
                     `${el.scrollWidth} px, has ${el.clientWidth} px`);
          break;
        }
      }
    }
  }
  for (const button of document.querySelectorAll('button[data-testid^="stBaseButton"]')) {
    for (const el of [button, ...button.querySelectorAll('*')]) {
      if (el.clientWidth > 0 && el.scrollWidth > el.clientWidth + 1) {
        found.push(`button "${name(button)}" needs ${el.scrollWidth} px, has ${el.clientWidth} px`);
        break;
      }
    }
  }
  for (const box of document.querySelectorAll('[data-testid="stSelectbox"], [data-testid="stMultiSelect"]')) {
    const label = name(box.querySelector('[data-testid="stWidgetLabel"]') || box);
    for (const el of box.querySelectorAll('[data-testid="stWidgetLabel"] *, [data-baseweb="select"] *')) {
      if (el.tagName === 'INPUT' || el.closest('svg') || !(el.innerText || '').trim()) continue;
      if (el.clientWidth > 0 && el.scrollWidth > el.clientWidth + 1) {
        found.push(`dropdown "${label}" cuts off "${name(el)}": needs ${el.scrollWidth} px, has ${el.clientWidth} px`);
        break;
      }
    }
  }
  const overlap = (a, b) => Math.min(a.right, b.right) - Math.max(a.left, b.left) > 1 &&
                            Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top) > 1;
  for (const plot of document.querySelectorAll('.js-plotly-plot')) {
    const legend = plot.querySelector('g.legend'), area = plot.querySelector('.draglayer .nsewdrag');
    const svg = plot.querySelector('svg.main-svg');
    if (!legend || !area || !svg) continue;
    const l = legend.getBoundingClientRect(), a = area.getBoundingClientRect(), s = svg.getBoundingClientRect();
    const title = name(plot.querySelector('.gtitle') || plot).slice(0, 40);
    if (overlap(l, a)) found.push(`legend of "${title}" covers its plot`);
    if (l.left < s.left - 1 || l.right > s.right + 1 || l.top < s.top - 1 || l.bottom > s.bottom + 1) {
      found.push(`legend of "${title}" runs outside its figure`);
    }
  }
  const frames = document.querySelectorAll('[data-testid="stDataFrame"]');
  frames.forEach((frame, f) => {
    const scroller = frame.querySelector('.dvn-scroller');
    const canvas = frame.querySelector('canvas[data-testid="data-grid-canvas"]');
    if (!scroller || !canvas) { found.push(`table ${f + 1}: not drawn`); return; }
    const head = Array.from(canvas.querySelectorAll('th')).map(th => th.innerText.trim()).join(', ');
    const label = `table ${f + 1} (${head.slice(0, 50)})`;
    if (scroller.scrollWidth > scroller.clientWidth + 1) {
      found.push(`${label}: columns need ${scroller.scrollWidth} px, the frame shows ${scroller.clientWidth} px`);
    }
    // What the canvas draws: column edges are the grid's vertical border lines in the header row;
    // a cell whose text is cut runs into its column's edge (text is clipped there, so ink
    // appears inside the cell's padding, which is empty when the text fits).
    const style = getComputedStyle(frame.querySelector('[style*="--gdg-border-color"]') || frame);
    const [br, bg, bb] = (style.getPropertyValue('--gdg-border-color').match(/[0-9a-f]{2}/gi) || ['e8', 'e5', 'e2'])
      .map(h => parseInt(h, 16));
    const scale = canvas.width / canvas.clientWidth;
    const w = canvas.width, h = canvas.height;
    const drawn = document.createElement('canvas');  // the cells' canvas with the header's canvas on top
    drawn.width = w;
    drawn.height = h;
    const ctx = drawn.getContext('2d');
    for (const layer of canvas.parentElement.querySelectorAll('canvas')) ctx.drawImage(layer, 0, 0);
    const px = ctx.getImageData(0, 0, w, h).data;
    const at = (x, y) => px.subarray(4 * (y * w + x), 4 * (y * w + x) + 3);
    const edges = [0];
    for (let x = 1; x < w; x++) {
      const [r, g, b] = at(x, Math.round(3 * scale));
      if (Math.abs(r - br) < 5 && Math.abs(g - bg) < 5 && Math.abs(b - bb) < 5 && x - edges[edges.length - 1] > 2) {
        edges.push(x);
      }
    }
    if (scroller.scrollWidth <= scroller.clientWidth + 1) edges.push(w);  // the last column ends at the frame
    const heads = Array.from(canvas.querySelectorAll('th')).map(th => th.innerText.trim());
    const row = Math.round(35 * scale);  // Streamlit's row (and header) height
    const inset = [Math.round(1.5 * scale), Math.round(4 * scale)];  // inside the 8 px padding, clear of the border
    for (let c = 0; c + 1 < edges.length; c++) {
      const cut = [];
      for (let y = 0; y + 1 < h; y++) {
        if (y % row < 4 || y % row > row - 4) continue;  // horizontal borders
        for (const x of [edges[c] + inset[0], edges[c] + inset[1], edges[c + 1] - inset[0], edges[c + 1] - inset[1]]) {
          const [r, g, b] = at(Math.min(Math.max(x, 0), w - 1), y);
          if (r < 150 && g < 150 && b < 150) { cut.push(Math.floor(y / row)); break; }
        }
      }
      const rows = [...new Set(cut)];
      if (rows.length) {
        const where = rows.map(r => r === 0 ? 'header' : `row ${r}`).slice(0, 6).join(', ');
        found.push(`${label}: column ${c + 1} "${heads[c] || ''}" cuts its text off (${where})`);
      }
    }
  });
  return found;
}"""


KEY_OVER_VIEW = """() => {
  const key = document.getElementById('hexlab-legend'), canvas = document.querySelector('canvas');
  if (!key || !canvas) return null;
  const k = key.getBoundingClientRect(), c = canvas.getBoundingClientRect();
  return Math.min(k.bottom, c.bottom) - Math.max(k.top, c.top) > 1 && Math.min(k.right, c.right) - Math.max(k.left, c.left) > 1;
}"""


def cut_off(page) -> list[str]:
    """Everything a user reads on the page that does not fit its box, or is covered (empty when all is fine)."""
    page.wait_for_function("""() => document.fonts.status === 'loaded' && Array.from(
        document.querySelectorAll('[data-testid="stDataFrame"]')).every(
        f => f.querySelector('canvas[data-testid="data-grid-canvas"] td'))""", timeout=60_000)  # fonts; every grid drawn
    found = page.evaluate(CUT_OFF)
    for i in range(page.locator(VIEWER).count()):  # each 3-D view: its colour key below the canvas, not over it
        frame = page.locator(VIEWER).nth(i).element_handle().content_frame()
        inner = frame.locator("iframe#viewer").element_handle().content_frame()
        inner.wait_for_function("() => document.querySelector('canvas') && document.getElementById('hexlab-legend')",
                                timeout=60_000)
        if inner.evaluate(KEY_OVER_VIEW):
            found.append(f"3-D view {i + 1}: its colour key covers the view")
    return found


def view_in_sight(page) -> list[str]:
    """The page's first 3-D view, wholly inside the window as the page opens (no scrolling)."""
    box = page.evaluate("""() => { window.scrollTo(0, 0); const r = document.querySelector(
        '[data-testid="stCustomComponentV1"]').getBoundingClientRect(); return [r.top, r.bottom, innerHeight]; }""")
    top, bottom, height = box
    return [] if 0 <= top and bottom <= height else [f"the 3-D view spans y = {top:.0f}..{bottom:.0f} px, "
                                                     f"the window {height} px: not all in sight"]


@pytest.fixture()
def laptop(page):
    page.set_viewport_size(LAPTOP)
    return page


def run_evolve(page):
    set_number(page, "Population", 20)
    set_number(page, "Generations", 10)
    page.get_by_role("button", name="Start").click()
    page.locator('[data-testid="stMetric"]', has_text="Wall time in the app").wait_for(timeout=180_000)
    wait_idle(page, timeout_ms=180_000)


def run_compare(page):
    run_comparison(page, 20, 10)


PAGES = {  # path -> what a student does first, and what must then be on the page
    "": (None, '[data-testid="stMetric"]'),
    "gait": (None, '[data-testid="stDataFrame"] >> nth=1'),
    "evolve": (run_evolve, '[data-testid="stDataFrame"]'),
    "compare": (run_compare, '[data-testid="stDataFrame"]'),
    "design": (None, '[data-testid="stDataFrame"]'),
    "robot": (None, '[data-testid="stMetric"]'),
}


@pytest.mark.parametrize("path", list(PAGES), ids=[p or "pose" for p in PAGES])
def test_nothing_a_user_reads_is_cut_off_at_1280_px(laptop, path):
    open_page(laptop, path)
    action, shown = PAGES[path]
    if action is not None:
        action(laptop)
    laptop.locator(shown).first.wait_for(timeout=120_000)
    wait_idle(laptop, timeout_ms=120_000)
    found = view_in_sight(laptop) if path == "" else []
    found += cut_off(laptop)
    assert not found, "cut off at 1280 px:\n" + "\n".join(found)


def test_illuminate_and_adapt_cut_off_nothing_at_1280_px(laptop):
    open_page(laptop, "illuminate")
    run_illumination(laptop, 400)
    found = cut_off(laptop)
    laptop.locator('[data-testid="stSidebarNav"] a', has_text="Adapt").click()  # same session: the map is kept
    laptop.locator("h1", has_text="Adapt").wait_for(timeout=120_000)
    wait_idle(laptop, timeout_ms=120_000)
    set_number(laptop, "Max trials", 5)
    laptop.get_by_role("button", name="Run the trials").click()
    laptop.locator('[data-testid="stMetric"]', has_text="Recovered").wait_for(timeout=240_000)
    wait_idle(laptop, timeout_ms=240_000)
    laptop.locator('[data-testid="stDataFrame"]').first.wait_for(timeout=60_000)
    found += cut_off(laptop)
    assert not found, "cut off at 1280 px:\n" + "\n".join(found)
