// Opens a `sypka report` page in headless Chromium (the viewer harness's, ../shared/viewer)
// and writes a PNG of it, failing when the page asks for anything beyond itself.
// Usage: node tools/shoot_report.js REPORT.html OUT.png [--height PX]
// Prints "request: URL" for every request the page makes, "sections: N" (the <section>s),
// "means: N" (the table cells of means), and "shoot_report.js: OK" when
//   * the only request is the page's own file (no network, no other file),
//   * no console error was logged,
//   * the page has the mass balance, at least one sensor section and a liner or flow figure.
// Exit 0 only then. Needs SYPKA_VIEWER_DIR (default ~/.cache/sypka-viewer) from setup.sh.
"use strict";
const fs = require("fs");
const os = require("os");
const path = require("path");
const { createRequire } = require("module");

async function main() {
  const [page_file, out, ...rest] = process.argv.slice(2);
  if (!page_file || !out) throw new Error("usage: node tools/shoot_report.js REPORT.html OUT.png [--height PX]");
  const height = rest[0] === "--height" ? Number(rest[1]) : 0;
  const cache = process.env.SYPKA_VIEWER_DIR || path.join(os.homedir(), ".cache", "sypka-viewer");
  const puppeteer = createRequire(path.join(cache, "package.json"))("puppeteer-core");
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "sypka-report-"));
  const url = "file://" + path.resolve(page_file);
  const failures = [];
  const browser = await puppeteer.launch({
    executablePath: "/usr/bin/chromium",
    headless: false, // --headless is passed below, as shot.js does
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run",
      "--disable-component-update", "--disable-sync", "--hide-scrollbars", `--user-data-dir=${profile}`],
    defaultViewport: { width: 1400, height: 900 },
  });
  try {
    const page = await browser.newPage();
    page.on("request", (r) => {
      console.log("request: " + r.url().slice(0, 200));
      if (r.url() !== url && !r.url().startsWith("data:")) failures.push("the page asked for " + r.url());
    });
    page.on("console", (m) => { if (m.type() === "error") failures.push("console error: " + m.text()); });
    page.on("pageerror", (e) => failures.push("page error: " + e.message));
    await page.goto(url, { waitUntil: "load", timeout: 120000 });
    const facts = await page.evaluate(() => ({
      sections: document.querySelectorAll("section").length,
      sensors: document.querySelectorAll("section[id^='/sensors/']").length,
      means: document.querySelectorAll("td.mean").length,
      balance: !!document.querySelector("#mass") && /inserted/.test(document.body.innerText),
      figures: document.querySelectorAll("figure svg").length,
      title: document.title,
    }));
    console.log(`title: ${facts.title}\nsections: ${facts.sections}\nsensor sections: ${facts.sensors}\nmeans: ${facts.means}\nfigures: ${facts.figures}`);
    if (!facts.balance) failures.push("no mass balance");
    if (facts.sensors < 1) failures.push("no sensor section");
    if (facts.figures < 1) failures.push("no liner map or flow snapshot");
    await page.screenshot({ path: out, fullPage: height === 0, clip: height > 0 ? { x: 0, y: 0, width: 1400, height } : undefined });
  } finally {
    await browser.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  for (const f of failures) console.log("FAIL: " + f);
  if (failures.length) process.exit(1);
  console.log("shoot_report.js: OK");
}

main().catch((e) => { console.log("FAIL: " + e.message); process.exit(1); });
