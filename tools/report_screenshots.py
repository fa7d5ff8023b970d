"""Screenshots of a reproduction report, one per section, as a reader sees it in a browser.

``python tools/report_screenshots.py runs/repro/report.html docs/screenshots`` opens the page in
headless Chromium (Debian's ``chromium`` package), finds where each section (``<h2>``) starts,
takes one tall screenshot and cuts it at those places into ``NN-<section>.png``. Needs Pillow
(it comes with matplotlib). Chromium is started with no network features, on a fresh profile.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]
PROBE = (
    '<script>window.addEventListener("load",()=>{const p=[...document.querySelectorAll("h2")]'
    '.map(h=>(h.id||h.textContent)+"|"+Math.round(h.getBoundingClientRect().top+window.scrollY));'
    'const e=document.createElement("pre");e.id="wmm-pos";e.textContent=p.join("\\n")+'
    '"\\nTOTAL|"+document.documentElement.scrollHeight;document.body.appendChild(e);});</script>'
)


def _chromium(args: list[str], profile: Path) -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        raise SystemExit("error: chromium not found (apt-get install chromium)")
    cmd = [exe, *FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180).stdout


def sections(page: Path, width: int, tmp: Path) -> tuple[list[tuple[str, int]], int]:
    probe = tmp / "probe.html"
    probe.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    dom = _chromium([f"--window-size={width},1500", "--dump-dom", probe.as_uri()], tmp / "p1")
    block = re.search(r'<pre id="wmm-pos">(.*?)</pre>', dom, re.S)
    if block is None:
        raise SystemExit("error: could not read the page's layout")
    rows = [line.rsplit("|", 1) for line in block.group(1).strip().splitlines()]
    total = int(rows[-1][1])
    return [(name, int(y)) for name, y in rows[:-1]], total


def main(argv: list[str]) -> int:
    from PIL import Image

    page, out = Path(argv[0]).resolve(), Path(argv[1])
    width = 1280
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        secs, total = sections(page, width, tmp)
        shot = tmp / "full.png"
        _chromium(
            [f"--window-size={width},{total + 40}", f"--screenshot={shot}", page.as_uri()],
            tmp / "p2",
        )
        im = Image.open(shot)
        starts = [0] + [max(0, y - 16) for _, y in secs]
        names = ["top"] + [re.sub(r"[^a-z0-9]+", "-", n.lower()).strip("-") for n, _ in secs]
        for i, (name, y0) in enumerate(zip(names, starts, strict=True)):
            y1 = starts[i + 1] if i + 1 < len(starts) else im.size[1]
            y1 = min(y1, y0 + 1600)  # a screenful or two: the start of the section
            im.crop((0, y0, width, y1)).save(out / f"{i:02d}-{name}.png")
            print(out / f"{i:02d}-{name}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
