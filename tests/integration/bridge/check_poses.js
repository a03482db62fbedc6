// Compares what client.js received with a trajectory.csv: every step of the
// record came on /scene exactly once, at the record's time, with every car's
// pose (px, py, phi) equal to the record's to 1e-6 and its box in the colour
// of the booth of its largest opinion entry.
//   node check_poses.js got.json trajectory.csv
"use strict";
const fs = require("fs");
const [gotFile, csvFile] = process.argv.slice(2);
const got = JSON.parse(fs.readFileSync(gotFile, "utf8"));
const lines = fs.readFileSync(csvFile, "utf8").trim().split("\n");
const head = lines[0].split(",");
const col = (name) => { const i = head.indexOf(name); if (i < 0) throw new Error("no column " + name); return i; };
const cars = head.filter((h) => /^car\d+_px$/.test(h)).length;
// the record's colours (episode.png's): booth b, 1-based
const boothColour = { 1: [0xff, 0x7f, 0x0e], 2: [0x94, 0x67, 0xbd] };
let bad = 0, checked = 0;
const fail = (m) => { if (bad++ < 10) console.error("FAIL: " + m); };
for (let r = 1; r < lines.length; ++r) {
  const c = lines[r].split(",").map(Number);
  const step = c[col("step")];
  const n = got.scene_count[step] || 0;
  if (n !== 1) { fail("step " + step + " came " + n + " times on /scene"); continue; }
  const s = got.scenes[step];
  if (Math.abs(s.t - c[col("t")]) > 1e-6) fail("step " + step + ": time " + s.t + ", record " + c[col("t")]);
  for (let i = 1; i <= cars; ++i) {
    const car = s.cars[i - 1];
    if (!car) { fail("step " + step + ": no car " + i); continue; }
    const want = { px: c[col("car" + i + "_px")], py: c[col("car" + i + "_py")], phi: c[col("car" + i + "_phi")] };
    let dphi = Math.abs(car.phi - want.phi) % (2 * Math.PI);
    dphi = Math.min(dphi, 2 * Math.PI - dphi);
    if (Math.abs(car.px - want.px) > 1e-6 || Math.abs(car.py - want.py) > 1e-6 || dphi > 1e-6) {
      fail("step " + step + " car " + i + ": pose " + JSON.stringify(car) + ", record " + JSON.stringify(want));
    }
    const z1 = c[col("agent" + i + "_z1")], z2 = c[col("agent" + i + "_z2")];
    const rgb = boothColour[z2 > z1 ? 2 : 1];
    const got255 = [car.color.r, car.color.g, car.color.b].map((v) => Math.round(v * 255));
    if (got255.some((v, j) => v !== rgb[j])) fail("step " + step + " car " + i + ": colour " + got255 + ", want " + rgb);
    ++checked;
  }
}
const extra = Object.keys(got.scene_count).filter((k) => got.scene_count[k] !== 1);
if (extra.length) fail("steps that came more than once: " + extra.slice(0, 5).join(", "));
console.log("check_poses: " + (lines.length - 1) + " steps, " + checked + " car poses checked, " + bad + " failures");
process.exit(bad ? 1 : 0);
