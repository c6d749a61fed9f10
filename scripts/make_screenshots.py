"""Make the README's picture of the HTML report: `python scripts/make_screenshots.py`.

Writes the report of a fixture with `meshcheck check --format html`, opens it in headless
Chromium (software WebGL) and saves the screenshot as docs/images/report.png. The page is the
code's own output; only the browser is outside the repository (Debian's `chromium`).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FIXTURE = REPO / "fixtures" / "fin.obj"
TARGET = REPO / "docs" / "images" / "report.png"


def main() -> int:
    sys.path.insert(0, str(REPO))  # run as a script: the repository's modules
    from scripts.chromium import find_chromium, flags

    browser = find_chromium()
    if browser is None:
        print("needs Chromium (apt-get install chromium)", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as work:
        page = Path(work) / "report.html"
        check = [sys.executable, "-m", "meshcheck", "check", "--no-cache", "--exit-zero"]
        subprocess.run(
            [*check, "--format", "html", "-o", str(page), str(FIXTURE.relative_to(REPO))],
            check=True,
            cwd=REPO,
        )
        shot = Path(work) / "shot.png"
        profile = Path(work) / "profile"
        subprocess.run(
            [
                browser,
                *flags(1200, 760),
                f"--user-data-dir={profile}",
                f"--screenshot={shot}",
                page.as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
        TARGET.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, TARGET)
    print(f"wrote {TARGET.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
