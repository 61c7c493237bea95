"""The first screen of every shipped case's report, in a headless browser (Debian chromium) at
1400 x 900: the findings summary lies wholly inside it and names the worst model and where.

Slow (it writes every case's fast report) and skipped without a chromium on PATH; the layout is
measured by the browser itself (a script appended to a copy of the page writes the bounding box
of the findings into the DOM, which ``--dump-dom`` prints)."""
import re
import shutil
import subprocess

import pytest

from .report_support import ROOT, shared_cache

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
WIDTH, HEIGHT = 1400, 900
CASES = sorted(p.name for p in (ROOT / "cases").glob("*.toml"))

PROBE = """<script>
const f = document.getElementById("findings"), r = f.getBoundingClientRect();
document.body.setAttribute("data-findings-bottom", String(r.bottom));
document.body.setAttribute("data-viewport", innerWidth + "x" + innerHeight);
</script></body>"""


def _browser(args):
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                           f"--window-size={WIDTH},{HEIGHT}", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (apt-get install chromium)")
@pytest.mark.parametrize("name", CASES)
def test_findings_fill_the_first_screen(name, tmp_path, tmp_path_factory):
    from validate.cache import Cache
    from validate.case import load_case
    from validate.profiles import get_profile
    from validate.report import write_report

    path, summ = write_report(load_case(ROOT / "cases" / name), get_profile("fast"), tmp_path,
                              Cache(shared_cache(tmp_path_factory)), progress=False)
    html = (path / "index.html").read_text()
    probe = path / "probe.html"
    probe.write_text(html.replace("</body>", PROBE, 1))
    dom = _browser(["--dump-dom", probe.as_uri()]).stdout
    bottom = float(re.search(r'data-findings-bottom="([0-9.]+)"', dom).group(1))
    assert bottom <= HEIGHT, f"the findings end at {bottom:.0f} px, below the first screen"
    shot = _browser([f"--screenshot={path / 'first_screen.png'}", (path / "index.html").as_uri()])
    assert (path / "first_screen.png").stat().st_size > 10_000, shot.stderr
    headline = re.search(r'<p class="headline">(.*?)</p>', html, re.S).group(1)
    if summ["curve_findings"]:      # judged over the FE's response curve: the worst |A / A_FE - 1|
        worst = max((f for f in summ["curve_findings"] if f["max_error"] is not None),
                    key=lambda f: abs(f["max_error"]))
        model, where = worst["model"], f"{worst['max_error_at']:.3f} rad/s"
    else:                           # the slewing runs: the worst peak tip error
        worst = max((f for f in summ["findings"] if f["worst_error_pct"] is not None),
                    key=lambda f: abs(f["worst_error_pct"]))
        model, where = worst["model"], re.search(r"Ng = [0-9.]+", worst["worst_at"]).group(0)
    assert model in headline and where in headline, headline
    print(f"{name}: findings end at {bottom:.0f} px of {HEIGHT}; worst {model} at {where}; "
          f"screenshot {path / 'first_screen.png'}")
