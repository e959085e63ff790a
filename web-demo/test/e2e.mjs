// End-to-end: real `touchless serve` processes on synthetic scripts, the demo page in Debian's
// headless Chromium driven by playwright-core. Asserts that a swipe moves the time window, a
// zoom changes the axis's span, a selection window selects the films under it (and the summary,
// Compare and the similarity map agree with it), a push opens the menu inside the chart, two
// users' cursors show, nothing overlaps or leaves the screen at three sizes, and that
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
  const page = async (s, path = "/", viewport = { width: 1600, height: 900 }) => {
    await closeAll();
    const srv = await serve(s);
    open.push(srv);
    const ctx = await browser.newContext({ viewport });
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

  const ready = (pg) => waitFor(pg, () => window.demo && window.demo.items.length > 0 && window.demo.connected);

  await check("a swipe moves the time window", async () => {
    const pg = await page("swipe");
    await ready(pg);
    // The script swipes left, right, up, down: left and right each move the window a page.
    await waitFor(pg, () => window.demo.counts.swipe > 0 && window.demo.scrolls > 0);
    const [from, to, range] = await pg.evaluate(() => [window.demo.initialWindow[0], window.demo.window[0], document.querySelector("#range").textContent]);
    const year = String(new Date(to).getFullYear());
    if (to === from || !range.includes(year)) throw new Error(`window did not move: ${new Date(from).toISOString()} → ${new Date(to).toISOString()}, range "${range}"`);
    await pg.waitForTimeout(600);
    await pg.screenshot({ path: `${OUT}/explorer-swipe.png` });
    await pg.screenshot({ path: `${OUT}/live-view.png`, clip: await pg.locator(".live").boundingBox() });
  });
  await check("a zoom changes the axis's span", async () => {
    const pg = await page("zoom");
    await ready(pg);
    // The drawn axis must be the new window's: every tick inside it, and not the ticks the
    // page opens on (each 1 January from 1998 to 2004). Read right after drawing.
    await waitFor(pg, () => window.demo.counts.zoom > 0 && Math.abs(window.demo.scale - 6) > 1.5);
    const axis = await pg.evaluate(() => new Promise((resolve) => {
      window.demo.flush();
      const dates = [...document.querySelectorAll("#timeline .axis .tick")].map((t) => +t.__data__);
      const [w0, w1] = window.demo.window, day = 86400000;
      const opening = [1998, 1999, 2000, 2001, 2002, 2003, 2004].map((y) => new Date(y, 0, 1).getTime());
      resolve({
        n: dates.length,
        inside: dates.every((d) => d >= w0 - day && d <= w1 + day),
        same: dates.length === opening.length && dates.every((d, i) => d === opening[i]),
        span: (w1 - w0) / (365.25 * day),
      });
    }));
    if (axis.n < 2 || !axis.inside || axis.same) throw new Error(`axis for a ${axis.span.toFixed(2)}-year window: ${JSON.stringify(axis)}`);
    await pg.screenshot({ path: `${OUT}/explorer-zoom.png` });
  });
  await check("a push opens the menu inside the chart", async () => {
    const pg = await page("push");
    await waitFor(pg, () => window.demo && window.demo.menuOpen === true, 60000);
    if (!(await pg.locator("#menu.open").count())) throw new Error("menu element not open");
    await pg.waitForTimeout(400);
    const out = await pg.evaluate(() => {
      const s = document.querySelector("#stage").getBoundingClientRect();
      return [...document.querySelectorAll("#menu .slice")].filter((e) => {
        const b = e.getBoundingClientRect();
        return b.left < s.left - 1 || b.right > s.right + 1 || b.top < s.top - 1 || b.bottom > s.bottom + 1;
      }).map((e) => e.textContent);
    });
    if (out.length) throw new Error(`menu items outside the chart: ${out}`);
    await pg.screenshot({ path: `${OUT}/explorer-menu.png` });
  });
  await check("a window selects the films under it; summary, compare and map agree", async () => {
    const pg = await page("window");
    // Stop at the first selection update so the rectangle is still on screen.
    await waitFor(pg, () => window.demo && window.demo.counts.window > 0 && window.demo.selected.size > 0);
    const got = await pg.evaluate(() => new Promise((resolve) => {
      window.demo.flush();
      const r = document.querySelector("#window-rect").getBoundingClientRect();
      const s = document.querySelector("#stage").getBoundingClientRect();
      // Independently of the page's own test: dots whose centres lie in the drawn rectangle,
      // shrunk and grown by half a pixel (its edges are drawn at fractional pixels).
      const inRect = (m) => [...document.querySelectorAll("#timeline circle")].filter((c) => {
        const cx = s.left + Number(c.getAttribute("cx")), cy = s.top + Number(c.getAttribute("cy"));
        const t = Date.parse(c.__data__.date);
        return cx >= r.left - m && cx <= r.right + m && cy >= r.top - m && cy <= r.bottom + m && t >= window.demo.window[0] && t <= window.demo.window[1];
      }).map((c) => c.__data__.id);
      resolve({
        within: inRect(-0.5), around: inRect(0.5), selected: [...window.demo.selected],
        marked: document.querySelectorAll("#timeline circle.sel").length,
        summary: Number(document.querySelector("#summary .count")?.textContent ?? -1),
        rectShown: getComputedStyle(document.querySelector("#window-rect")).display !== "none",
      });
    }));
    if (!got.rectShown) throw new Error("selection rectangle not shown");
    const sel = new Set(got.selected), around = new Set(got.around);
    const missed = got.within.filter((i) => !sel.has(i)), outside = got.selected.filter((i) => !around.has(i));
    if (missed.length || outside.length) throw new Error(`${got.selected.length} selected: ${missed.length} in the rectangle not selected, ${outside.length} selected outside it`);
    if (got.summary !== got.selected.length || got.marked !== got.selected.length) throw new Error(`summary says ${got.summary}, ${got.marked} marked, ${got.selected.length} selected`);
    await pg.screenshot({ path: `${OUT}/explorer-window.png` });
    // Compare, as the menu's Compare does: at least one attribute with a finite statistic.
    await pg.evaluate(() => window.demo.choose("Compare"));
    const rows = await pg.evaluate(() => [...document.querySelectorAll("#compare .cmp.attrs tr")].slice(1).map((r) => Number(r.querySelector(".stat").textContent)));
    if (!rows.length || !rows.every(Number.isFinite)) throw new Error(`compare rows: ${rows}`);
    await pg.screenshot({ path: `${OUT}/explorer-compare.png` });
    // The map highlights the same films.
    await pg.evaluate(() => window.demo.choose("Map"));
    // Read right after drawing any pending change.
    const map = await pg.evaluate(() => new Promise((resolve) => window.demo.flush() ?? resolve({
      visible: !document.querySelector("#map").hasAttribute("hidden"),
      ids: [...document.querySelectorAll("#map circle.sel")].map((c) => c.__data__.id).sort((a, b) => a - b).join(),
      selected: [...new Set([...window.demo.selections.values()].flatMap((s) => [...s]))].sort((a, b) => a - b).join(),
    })));
    if (!map.visible || map.ids !== map.selected) throw new Error(`map shows ${map.ids.split(",").length} highlighted, ${map.selected.split(",").length} selected`);
    await pg.screenshot({ path: `${OUT}/explorer-map.png` });
  });
  await check("two users' cursors are both shown", async () => {
    const pg = await page("demo");
    await ready(pg);
    await waitFor(pg, () => new Set([...document.querySelectorAll(".cursor")].filter((c) => getComputedStyle(c).display !== "none").map((c) => c.dataset.user)).size >= 2);
    const labels = await pg.evaluate(() => [...document.querySelectorAll(".cursor")].map((c) => c.textContent).sort().join());
    if (labels !== "0,1") throw new Error(`cursor labels ${labels}`);
    await pg.screenshot({ path: `${OUT}/explorer-two-users.png` });
  });
  for (const [w, h] of [[1024, 768], [1600, 900], [2500, 800]]) {
    await check(`nothing overlaps or leaves the screen at ${w}x${h}`, async () => {
      const pg = await page("idle", "/", { width: w, height: h });
      await ready(pg);
      // A selection fills the side panel, and the menu opens in the chart's corner.
      await pg.evaluate(() => { window.demo.selections.set(0, new Set([1, 2, 3, 500, 900])); window.demo.selected = window.demo.selections.get(0); window.demo.owner = 0; window.demo.choose("Summary"); window.demo.openMenu([0, 0], 0); });
      await pg.waitForTimeout(500);
      const bad = await pg.evaluate(() => {
        const els = [...document.querySelectorAll("[data-control]")].filter((e) => e.getClientRects().length);
        const box = (e) => e.getBoundingClientRect();
        const faults = [];
        const name = (e) => e.id || e.className || e.textContent.slice(0, 20);
        for (const e of els) {
          const b = box(e);
          if (b.left < -0.5 || b.top < -0.5 || b.right > innerWidth + 0.5 || b.bottom > innerHeight + 0.5) faults.push(`${name(e)} leaves the viewport`);
        }
        for (let i = 0; i < els.length; i++) for (let j = i + 1; j < els.length; j++) {
          const [a, c] = [els[i], els[j]];
          if (a.contains(c) || c.contains(a)) continue;
          const p = box(a), q = box(c);
          const ov = Math.min(p.right, q.right) - Math.max(p.left, q.left), oh = Math.min(p.bottom, q.bottom) - Math.max(p.top, q.top);
          if (ov > 0.5 && oh > 0.5) faults.push(`${name(a)} overlaps ${name(c)}`);
        }
        return faults;
      });
      await pg.screenshot({ path: `${OUT}/layout-${w}x${h}.png` });
      if (bad.length) throw new Error(bad.slice(0, 6).join("; "));
    });
  }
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
