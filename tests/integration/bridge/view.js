// The bridge's browser page in headless Chromium (playwright-core driving
// Debian's /usr/bin/chromium): opens http://HOST:PORT/?pause_at=K during a
// replay, waits until step K is drawn, saves a screenshot, and checks it: at
// each car's recorded position (trajectory.csv, step K) the screenshot has
// the colour of the booth of the car's largest opinion entry, and the page
// logged no error.
//   node view.js --url http://127.0.0.1:8765/ --csv trajectory.csv --step 60 --shot view.png
"use strict";
const fs = require("fs");
const os = require("os");
const path = require("path");
const { chromium } = require("playwright-core");

const args = process.argv.slice(2);
const opt = { url: "", csv: "", step: 60, shot: "", timeout: 90 };
for (let i = 0; i < args.length; i += 2) opt[args[i].replace(/^--/, "")] = args[i + 1];
opt.step = Number(opt.step);

const lines = fs.readFileSync(opt.csv, "utf8").trim().split("\n");
const head = lines[0].split(",");
const row = lines.slice(1).map((l) => l.split(",").map(Number)).find((c) => c[0] === opt.step);
if (!row) { console.error("FAIL: no step " + opt.step + " in " + opt.csv); process.exit(1); }
const col = (n) => row[head.indexOf(n)];
const cars = head.filter((h) => /^car\d+_px$/.test(h)).length;
const boothColour = { 1: [0xff, 0x7f, 0x0e], 2: [0x94, 0x67, 0xbd] };

(async () => {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "og-chromium-"));
  const browser = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.OG_CHROMIUM || "/usr/bin/chromium",
    headless: true,
    viewport: { width: 1240, height: 520 },
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  const problems = [];
  const page = await browser.newPage();
  page.on("console", (m) => { if (m.type() === "error") problems.push("console error: " + m.text()); });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  page.on("requestfailed", (r) => problems.push("request failed: " + r.url()));
  await page.goto(opt.url + "?pause_at=" + opt.step);
  await page.waitForFunction((k) => window.ogView && window.ogView.drawnStep >= k, opt.step,
                             { timeout: opt.timeout * 1000 });
  const drawn = await page.evaluate(() => window.ogView.drawnStep);
  // where the record puts each car, in the page's pixels
  const where = [];
  for (let i = 1; i <= cars; ++i) {
    const [x, y] = await page.evaluate(([px, py]) => {
      const r = document.getElementById("road").getBoundingClientRect();
      const [u, v] = window.ogView.toPixel(px, py);
      return [r.left + u, r.top + v];
    }, [col("car" + i + "_px"), col("car" + i + "_py")]);
    const booth = col("agent" + i + "_z2") > col("agent" + i + "_z1") ? 2 : 1;
    where.push({ car: i, x: Math.round(x), y: Math.round(y), booth: booth });
  }
  await page.screenshot({ path: opt.shot });
  // the screenshot's pixels, decoded by the browser from the PNG file
  const png = fs.readFileSync(opt.shot).toString("base64");
  const probe = await browser.newPage();
  const pixels = await probe.evaluate(async ([data, pts]) => {
    const img = new Image();
    img.src = "data:image/png;base64," + data;
    await img.decode();
    const c = document.createElement("canvas");
    c.width = img.width; c.height = img.height;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    return pts.map((p) => Array.from(g.getImageData(p.x, p.y, 1, 1).data.slice(0, 3)));
  }, [png, where.concat([{ x: 5, y: 5 }])]);
  let bad = 0;
  if (drawn !== opt.step) { problems.push("drew step " + drawn + ", asked to pause at " + opt.step); }
  for (let i = 0; i < where.length; ++i) {
    const want = boothColour[where[i].booth];
    const got = pixels[i];
    const ok = got.every((v, j) => Math.abs(v - want[j]) <= 8);
    console.log("car " + where[i].car + " at pixel (" + where[i].x + ", " + where[i].y + "): rgb " + got +
                ", booth " + where[i].booth + " colour " + want + (ok ? "" : "  <- wrong"));
    if (!ok) ++bad;
  }
  const corner = pixels[where.length];
  if (Object.values(boothColour).some((c) => c.every((v, j) => Math.abs(v - corner[j]) <= 8))) {
    problems.push("the corner has a car's colour: the check could not tell");
  }
  for (const p of problems) console.error("FAIL: " + p);
  await browser.close();
  fs.rmSync(profile, { recursive: true, force: true });
  console.log("view.js: step " + drawn + " drawn, " + where.length + " cars checked, " + (bad + problems.length) + " failures; screenshot " + opt.shot);
  process.exit(bad + problems.length ? 1 : 0);
})().catch((e) => { console.error("FAIL: " + (e && e.stack ? e.stack : e)); process.exit(1); });
