// Browser test of `veer drive`: Debian's Chromium, headless, driven by playwright-core.
//
// Starts the binary on a free port (`--port 0`, the address read from its first line),
// opens the page, drives with the keyboard and checks, from the state the page exposes on
// `window.veerState` (the latest frame from the binary):
//   1. the robot moves under the arrow keys;
//   2. with the assist off the applied steering is the operator's, and switching the assist
//      on near a wall makes them differ (the assist steers away from the wall);
//   3. on-off mode keeps only forward on/off (zero operator steering);
//   4. restart starts drive 2 with the counters cleared;
//   5. Ctrl-C (SIGINT) ends the binary cleanly with both drives recorded as CSV.
// A screenshot is saved as $OUT_DIR/drive.png (with the assist correcting near the wall).
//
// Environment: VEER_BIN (the binary), OUT_DIR (for the screenshot and recordings).

import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, existsSync, rmSync, mkdirSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { chromium } from "playwright-core";

const BIN = process.env.VEER_BIN;
const OUT = process.env.OUT_DIR;
if (!BIN || !OUT) throw new Error("set VEER_BIN and OUT_DIR");
mkdirSync(OUT, { recursive: true });
const record = join(OUT, "drive.csv");
for (const f of ["drive.csv", "drive-2.csv", "drive.png", "failure.png"]) rmSync(join(OUT, f), { force: true });

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
function check(cond, what) {
  if (!cond) throw new Error("FAILED: " + what);
  console.log("ok - " + what);
}

// ---- the binary
const veer = spawn(BIN, ["drive", "course-fig4", "--port", "0", "--assist", "off",
  "--assist-preset", "veer-calibrated", "--record", record], { stdio: ["ignore", "pipe", "pipe"] });
let stdout = "", stderr = "";
veer.stdout.on("data", (d) => { stdout += d; });
veer.stderr.on("data", (d) => { stderr += d; });
const exited = new Promise((r) => veer.on("exit", (code, signal) => r({ code, signal })));

async function waitFor(cond, ms, what) {
  const until = Date.now() + ms;
  while (Date.now() < until) {
    const v = await cond();
    if (v) return v;
    await sleep(25);
  }
  throw new Error("timed out waiting for " + what);
}

let context, page;
const userDir = mkdtempSync(join(tmpdir(), "veer-chromium-"));
try {
  const url = await waitFor(() => (stdout.match(/open (http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]{32})/) || [])[1], 60000, "the URL with its token");
  console.log("# veer drive at " + url);

  context = await chromium.launchPersistentContext(userDir, {
    executablePath: "/usr/bin/chromium",
    headless: true,
    viewport: { width: 1280, height: 760 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
      "--disable-quic"],
  });
  page = context.pages()[0] || await context.newPage();
  const consoleErrors = [];
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.veerState && window.veerWorld && window.veerRole === "driver", null, { timeout: 30000 });
  const state = () => page.evaluate(() => window.veerState);
  // Keep every frame the page receives, to check relations frame by frame.
  await page.evaluate(() => {
    window.__frames = []; let seen = -1;
    setInterval(() => { if (window.veerFrames !== seen) { seen = window.veerFrames; window.__frames.push(window.veerState); } }, 5);
  });
  const frames = async () => { const f = await page.evaluate(() => window.__frames); await page.evaluate(() => { window.__frames = []; }); return f; };

  let st = await state();
  check(st.type === "state" && st.assist === false && st.mode === "full", "page connected as driver, assist off, full control");
  check(await page.evaluate(() => window.veerWorld.shapes.length > 0 && window.veerWorld.sensors.length === 4), "course and sensors received");

  // 1. Forward.
  const x0 = st.x_m;
  await page.keyboard.down("ArrowUp");
  await waitFor(async () => (await state()).x_m > x0 + 0.15, 10000, "the robot to move forward");
  st = await state();
  check(st.x_m > x0 + 0.15 && st.ux_mps > 0.05, `the robot moves under the arrow keys (x ${x0.toFixed(2)} -> ${st.x_m.toFixed(2)} m)`);

  // 2. Toward the left wall with the assist off: applied steering is the operator's.
  await page.keyboard.down("ArrowLeft");
  await waitFor(async () => { const s = await state(); return s.readings[0] !== null && s.readings[0] < 0.2 || s.touching; }, 10000, "the left wall to come near");
  let f = await frames();
  check(f.length > 10 && f.every((s) => s.assist === false && s.steer_rad === s.op_steer_rad && s.correction_rad === 0),
    `assist off: applied steering equals the operator's in all ${f.length} frames`);
  check(f.some((s) => s.op_steer_rad > 0.1), "the operator steers left (the keys ramp the stick)");

  // Switch the assist on, still steering toward the wall.
  await page.keyboard.press("KeyX");
  await waitFor(async () => (await state()).assist === true, 5000, "the assist to switch on");
  await waitFor(async () => { const s = await state(); return s.op_steer_rad - s.steer_rad > 0.02; }, 5000, "the assist to correct");
  await sleep(300);
  f = (await frames()).filter((s) => s.assist);
  const corr = f.map((s) => s.op_steer_rad - s.steer_rad);
  check(f.length > 0 && Math.max(...corr) > 0.02,
    `assist on near the wall: applied steering differs from the operator's (largest correction ${Math.max(...corr).toFixed(3)} rad, to the right)`);
  st = await state();
  await page.screenshot({ path: join(OUT, "drive.png") });
  console.log(`# screenshot ${join(OUT, "drive.png")}: x ${st.x_m.toFixed(2)} y ${st.y_m.toFixed(2)}, op ${st.op_steer_rad.toFixed(3)} rad, applied ${st.steer_rad.toFixed(3)} rad, readings ${JSON.stringify(st.readings.map((r) => r === null ? null : +r.toFixed(3)))}, collisions ${st.collisions}, active ${st.active}`);
  const panel = await page.evaluate(() => document.getElementById("assist").textContent);
  check(panel === "ON", "the panel shows the assist ON");

  // 3. On-off mode: only forward on/off counts.
  await page.keyboard.press("KeyM");
  await waitFor(async () => (await state()).mode === "on-off", 5000, "on-off mode");
  await sleep(200);
  f = (await frames()).filter((s) => s.mode === "on-off" && !s.stale);
  check(f.length > 0 && f.every((s) => s.op_steer_rad === 0) && f.some((s) => Math.abs(s.op_force_n - 0.5405) < 1e-9),
    "on-off mode: zero operator steering, full forward force while up is held");
  await page.keyboard.up("ArrowLeft");
  await page.keyboard.up("ArrowUp");

  // 4. Restart, once the released keys have brought the stick back to centre.
  await waitFor(() => page.evaluate(() => window.veerInput.steer === 0 && window.veerInput.throttle === 0), 5000, "the stick to centre");
  await page.keyboard.press("KeyR");
  await waitFor(async () => (await state()).drive === 2, 5000, "drive 2");
  st = await state();
  check(st.collisions === 0 && Math.hypot(st.x_m, st.y_m) < 0.01 && st.timer_s === 0, `restart: back at the start, counters cleared (${JSON.stringify([st.x_m, st.y_m, st.collisions, st.timer_s])})`);
  check(consoleErrors.length === 0, "no errors on the page's console" + (consoleErrors.length ? ": " + consoleErrors.join("; ") : ""));

  await context.close(); context = null;
  // 5. Ctrl-C.
  veer.kill("SIGINT");
  const { code, signal } = await Promise.race([exited, sleep(15000).then(() => ({ code: "timeout" }))]);
  check(code === 0, `SIGINT ends veer drive cleanly (exit ${code}${signal ? ", " + signal : ""})`);
  for (const [file, minRows] of [[record, 100], [join(OUT, "drive-2.csv"), 1]]) {
    check(existsSync(file), `recording ${file} written`);
    const lines = readFileSync(file, "utf8").trim().split("\n");
    check(lines[0].startsWith("t_s,steer_rad,force_n,v_s_v,v_f_v") && lines.length > minRows,
      `${file}: replay columns, ${lines.length - 1} rows`);
  }
  console.log("# all browser checks passed");
} catch (e) {
  console.error(e.message || e);
  if (page) await page.screenshot({ path: join(OUT, "failure.png") }).catch(() => {});
  console.error("--- veer stdout\n" + stdout + "--- veer stderr\n" + stderr);
  process.exitCode = 1;
} finally {
  if (context) await context.close().catch(() => {});
  if (veer.exitCode === null) veer.kill("SIGKILL");
  rmSync(userDir, { recursive: true, force: true });
}
