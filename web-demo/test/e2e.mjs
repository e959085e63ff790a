// End-to-end: real `touchless serve` processes on synthetic scripts, the demo page in Debian's
// headless Chromium driven by playwright-core. Asserts that a swipe scrolls the timeline, a
// zoom changes its scale, a selection window selects items, a push opens the menu, and that
// pointer events reach a plain multi-touch page through the client, and that one of LeapJS's own
// example pages (its CSS visualizer, unchanged) draws the hands from touchless's LeapJS endpoint. Screenshots go to
// target/e2e/ (test artefacts).
//   node web-demo/test/e2e.mjs   (from the repository root, after `cargo build`)
import { spawn } from "node:child_process";
import { mkdirSync, existsSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

// Run from the repository root, wherever npm was started: the server serves ./web-demo.
process.chdir(fileURLToPath(new URL("../../", import.meta.url)));

const BIN = process.env.TOUCHLESS_BIN ?? "target/debug/touchless";
const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";
const OUT = "target/e2e";
mkdirSync(OUT, { recursive: true });
if (!existsSync(BIN)) throw new Error(`${BIN} not found: run cargo build first`);
if (!existsSync(CHROMIUM)) {
  // CI installs Chromium (.ci/run) and must run these tests; elsewhere say plainly they did not run.
  const msg = `e2e: ${CHROMIUM} not found (Debian: apt-get install chromium); the browser tests did not run`;
  if (process.env.CI) throw new Error(msg);
  console.log("SKIPPED " + msg);
  process.exit(0);
}

function serve(script, leap = ["--no-leap"]) {
  return new Promise((resolve, reject) => {
    const p = spawn(BIN, ["serve", "--source", `synth:${script}`, "--http", "127.0.0.1:0", "--no-tuio", ...leap], { stdio: ["ignore", "ignore", "pipe"] });
    let err = "";
    const timer = setTimeout(() => reject(new Error(`serve ${script} did not start: ${err}`)), 30000);
    p.stderr.on("data", (d) => {
      err += d;
      const m = /serving on http:\/\/([\d.]+:\d+) /.exec(err);
      if (m) { clearTimeout(timer); resolve({ p, url: `http://${m[1]}` }); }
    });
    p.on("exit", (c) => reject(new Error(`serve ${script} exited ${c}: ${err}`)));
  });
}

const results = [];
async function check(name, fn) {
  const t0 = Date.now();
  try {
    await fn();
    results.push([name, "ok", Date.now() - t0]);
  } catch (e) {
    results.push([name, "FAILED: " + e.message, Date.now() - t0]);
  }
}

const browser = await chromium.launch({
  executablePath: CHROMIUM,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
// One server and one page at a time: the machine has two cores, and a starved engine
// would miss gestures.
const open = [];
async function closeAll() {
  while (open.length) {
    const o = open.pop();
    if (o.ctx) await o.ctx.close().catch(() => {});
    if (o.p) o.p.kill("SIGTERM");
  }
}
try {
  const page = async (s, path = "/") => {
    await closeAll();
    const srv = await serve(s);
    open.push(srv);
    const ctx = await browser.newContext({ viewport: { width: 1600, height: 900 } });
    open.push({ ctx });
    const pg = await ctx.newPage();
    pg.on("pageerror", (e) => console.error(`[${s}] page error: ${e.message}`));
    pg.on("console", (m) => m.type() === "error" && console.error(`[${s}] console: ${m.text()} ${JSON.stringify(m.location())}`));
    pg.on("requestfailed", (r) => console.error(`[${s}] request failed: ${r.url()} ${r.failure()?.errorText}`));
    await pg.goto(srv.url + path);
    return pg;
  };
  const waitFor = async (pg, expr, ms = 40000) => {
    try {
      return await pg.waitForFunction(expr, null, { timeout: ms, polling: 100 });
    } catch (e) {
      // Say what the page saw.
      const seen = await pg.evaluate(() => window.demo && JSON.stringify({ connected: window.demo.connected, frames: window.demo.frames, counts: window.demo.counts, scrolls: window.demo.scrolls, selected: window.demo.selected.size })).catch(() => "?");
      throw new Error(`${e.message.split("\n")[0]}; page state ${seen}`);
    }
  };

  await check("a swipe scrolls the timeline", async () => {
    const pg = await page("swipe");
    await waitFor(pg, () => window.demo && window.demo.items.length > 0 && window.demo.connected);
    // The script swipes left, right, up, down: the first moves the timeline on.
    await waitFor(pg, () => window.demo.counts.swipe > 0 && window.demo.scrolls > 0);
    await pg.waitForTimeout(600);
    await pg.screenshot({ path: `${OUT}/explorer-swipe.png` });
    await pg.screenshot({ path: `${OUT}/live-view.png`, clip: await pg.locator(".live").boundingBox() });
  });
  await check("a zoom changes the timeline's scale", async () => {
    const pg = await page("zoom");
    await waitFor(pg, () => window.demo && window.demo.counts.zoom > 0 && Math.abs(window.demo.scale - 1) > 0.05);
    await pg.screenshot({ path: `${OUT}/explorer-zoom.png` });
  });
  await check("a push opens the menu", async () => {
    const pg = await page("push");
    await waitFor(pg, () => window.demo && window.demo.menuOpen === true, 60000);
    if (!(await pg.locator("#menu.open").count())) throw new Error("menu element not open");
    await pg.waitForTimeout(400);
    await pg.screenshot({ path: `${OUT}/explorer-menu.png` });
  });
  await check("a selection window selects items", async () => {
    const pg = await page("window");
    await waitFor(pg, () => window.demo && window.demo.counts.window > 0 && window.demo.selected.size > 0);
    const n = await pg.locator(".item.selected").count();
    if (n < 1) throw new Error("no item marked selected");
    await pg.screenshot({ path: `${OUT}/explorer-window.png` });
  });
  await check("pointer events reach a plain multi-touch page", async () => {
    const pg = await page("swipe", "/pointer-test.html");
    await waitFor(pg, () => window.pointerLog && window.pointerLog.filter((e) => e.type === "pointerdown").length >= 2 && window.pointerLog.some((e) => e.type === "pointermove"));
    const log = await pg.evaluate(() => window.pointerLog);
    if (!log.every((e) => e.pointerType === "touch")) throw new Error("pointerType is not touch");
    await pg.screenshot({ path: `${OUT}/pointer-test.png` });
  });
  await check("a LeapJS example page draws the hands", async () => {
    // The page connects where LeapJS always did, the Leap service's 127.0.0.1:6437.
    await closeAll();
    open.push(await serve("counting", ["--leap", "127.0.0.1:6437"]));
    const ctx = await browser.newContext({ viewport: { width: 1200, height: 800 } });
    open.push({ ctx });
    const pg = await ctx.newPage();
    pg.on("pageerror", (e) => console.error(`[leapjs] page error: ${e.message}`));
    await pg.goto(new URL("node_modules/leapjs/examples/css-visualizer.html", new URL("../", import.meta.url)).href);
    // One div per finger part (id "POINTABLE_PART") and one per hand (its id).
    await pg.waitForFunction(() => document.querySelectorAll('#scene [id*="_"]').length >= 8, null, { timeout: 40000, polling: 100 });
    await pg.waitForTimeout(500);
    await pg.screenshot({ path: `${OUT}/leapjs-css-visualizer.png` });
  });
} finally {
  await closeAll();
  await browser.close();
}
for (const [n, r, ms] of results) console.log(`${r === "ok" ? "ok  " : "FAIL"} ${n} (${(ms / 1000).toFixed(1)} s)${r === "ok" ? "" : " — " + r}`);
const failed = results.filter((r) => r[1] !== "ok").length;
console.log(`e2e: ${results.length - failed} passed, ${failed} failed; screenshots in ${OUT}/`);
process.exit(failed ? 1 : 0);
