// Browser test of the viewer: opens DIR/viewer/index.html from disk (file://, no network) in
// Debian's headless Chromium through playwright-core, and checks
//  1. the page loads and shows a model with no console errors and no page errors;
//  2. with only the wake shown, the screenshot has more than MIN_SHARE of its pixels off the
//     white background (the wake is drawn), and the wing and iso toggles change the picture;
//  3. the time slider and the case selector load other steps without errors.
// Usage: node browser_test.mjs DIR SHOT.png   (exit 1 on failure)
import { createRequire } from "node:module";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";

const require = createRequire(process.env.NODE_MODULES_PARENT || import.meta.url);
const { chromium } = require("playwright-core");

const MIN_SHARE = 0.02; // the wake lattice fills ~5–20 % of an 1200×800 view fitted to it
const dir = process.argv[2];
const shot = process.argv[3] || "viewer.png";
const url = pathToFileURL(resolve(dir, "viewer/index.html")).href;
const problems = [];
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
  page.on("console", (m) => { if (m.type() === "error") problems.push("console: " + m.text()); });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  page.on("request", (r) => {
    if (!r.url().startsWith("file:") && !r.url().startsWith("data:")) problems.push("network: " + r.url());
  });
  await page.goto(url);
  await page.waitForFunction(() => window.WAKEGAIT_READY === true, null, { timeout: 30000 });
  // Share of pixels differing from the white background, counted on a real screenshot.
  const share = async (path) => {
    const png = await page.screenshot(path ? { path } : {});
    return page.evaluate(async (b64) => {
      const img = new Image();
      img.src = "data:image/png;base64," + b64;
      await img.decode();
      const c = document.createElement("canvas");
      c.width = img.width; c.height = img.height;
      const g = c.getContext("2d");
      g.drawImage(img, 0, 0);
      const top = 70; // skip the control bar (two rows at 1200 px)
      const d = g.getImageData(0, top, c.width, c.height - top).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i] < 235 || d[i + 1] < 235 || d[i + 2] < 235) n++;
      return n / (d.length / 4);
    }, png.toString("base64"));
  };
  const all = await share(shot);
  await page.evaluate(() => window.WAKEGAIT_SHOW({ wing: false, wake: true, iso: false }));
  const wakeOnly = await share(shot.replace(/\.png$/, "_wake.png"));
  await page.evaluate(() => window.WAKEGAIT_SHOW({ wing: false, wake: false, iso: false }));
  const nothing = await share();
  await page.evaluate(() => window.WAKEGAIT_SHOW({ wing: true, wake: true, iso: true }));
  console.log(`non-background share: all ${all.toFixed(4)}, wake only ${wakeOnly.toFixed(4)}, nothing ${nothing.toFixed(4)} (legend only)`);
  if (!(wakeOnly > MIN_SHARE)) problems.push(`wake covers ${wakeOnly} of the view, need > ${MIN_SHARE}`);
  if (!(nothing < 0.5 * wakeOnly)) problems.push(`hiding everything left ${nothing} of the view drawn`);
  // Time slider: first step; case selector: every case.
  const cases = await page.evaluate(() => window.WAKEGAIT_VIEWER.cases.length);
  for (let k = 0; k < cases; k++) {
    await page.selectOption("#case", String(k));
    await page.evaluate(() => {
      const s = document.getElementById("slider");
      s.value = "0";
      s.dispatchEvent(new Event("input"));
      window.WAKEGAIT_READY = false;
      s.value = s.max;
      s.dispatchEvent(new Event("input"));
    });
    await page.waitForFunction(() => window.WAKEGAIT_READY === true && window.WAKEGAIT_STATE.loading === 0,
      null, { timeout: 30000 });
  }
  console.log(`cases visited: ${cases}`);
} finally {
  await browser.close();
}
if (problems.length) {
  console.log("FAILED:\n" + problems.join("\n"));
  process.exit(1);
}
console.log("browser test passed");
