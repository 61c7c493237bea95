"""The committed T-beam report opened in a real browser (Debian's chromium, headless): every
figure loads, and the findings box is the first thing on the page. Slow, and skipped where no
chromium is installed (``apt install chromium``)."""
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REPORT = ROOT / "reports" / "tbeam_chen2022"
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")

#: run by the page once loaded: what the browser itself measured, written onto <body> so that
#: --dump-dom carries it out
PROBE = """<script>window.addEventListener("load", () => {
  const imgs = [...document.images], box = document.getElementById("findings");
  document.body.dataset.images = imgs.length;
  document.body.dataset.loaded = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  document.body.dataset.findingsTop = box ? Math.round(box.getBoundingClientRect().top) : -1;
  document.body.dataset.firstSection = (document.querySelector("section") || {}).id || "";
});</script>"""


def _chromium(*args, timeout=120):
    return subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
@pytest.mark.skipif(BROWSER is None, reason="no chromium installed (apt install chromium)")
def test_committed_report_renders_in_a_real_browser(tmp_path):
    page = tmp_path / "tbeam_chen2022"
    shutil.copytree(REPORT, page)
    html = (page / "index.html").read_text()
    (page / "probe.html").write_text(html.replace("</body>", PROBE + "</body>"))
    dom = _chromium("--virtual-time-budget=10000", "--dump-dom", (page / "probe.html").as_uri()).stdout
    body = re.search(r"<body([^>]*)>", dom).group(1)
    got = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', body))
    assert int(got["images"]) >= 10 and got["loaded"] == got["images"], got
    assert got["first-section"] == "findings"
    assert 0 <= int(got["findings-top"]) < 400, got          # on the first screen, under the title
    shot = tmp_path / "top.png"
    _chromium(f"--screenshot={shot}", "--window-size=1400,1000", (page / "index.html").as_uri())
    assert shot.stat().st_size > 50_000                     # a rendered page, not a blank one
