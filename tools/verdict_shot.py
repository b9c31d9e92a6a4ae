"""Screenshot a report's verdict box (the README's figure): python verdict_shot.py PAGE OUT.png

Runs headless Chromium through playwright (the venv ../shared/tools/report-shots.sh makes)."""
import shutil
import sys

from playwright.sync_api import sync_playwright

page_path, out = sys.argv[1], sys.argv[2]
with sync_playwright() as p:
    browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
    page = browser.new_page(viewport={"width": 1100, "height": 900})
    page.goto("file://" + page_path, wait_until="load")
    page.locator("section.verdict").screenshot(path=out)
    browser.close()
