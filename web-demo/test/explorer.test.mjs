// The explorer's logic (explorer-core.js) and its dataset (data/items.json, rebuilt from
// vega-datasets by scripts/build-items.mjs).
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { compare, histogram, pageWindow, plausibleLatency, RateMeter, summarise, zoomWindow } from "../explorer-core.js";
import { build, isoDate, pca2 } from "../scripts/build-items.mjs";

const DAY = 86400000;

test("a page moves the window by its own span and stops at the data's ends, saying which", () => {
  assert.deepEqual(pageWindow([100, 200], 1, [0, 1000]), { window: [200, 300], stop: null });
  assert.deepEqual(pageWindow([100, 200], -1, [0, 1000]), { window: [0, 100], stop: null });
  assert.deepEqual(pageWindow([50, 150], -1, [0, 1000]), { window: [0, 100], stop: "start" });
  assert.deepEqual(pageWindow([850, 950], 1, [0, 1000]), { window: [900, 1000], stop: "end" });
});

test("a zoom scales the span around the given point, which stays put", () => {
  const ext = [0, 1000 * DAY];
  const w = zoomWindow([100 * DAY, 300 * DAY], 2, 0.25, ext);
  assert.equal(w[1] - w[0], 100 * DAY);
  // The time a quarter of the way across, day 150, is still a quarter of the way across.
  assert.equal(w[0] + 0.25 * (w[1] - w[0]), 150 * DAY);
  const out = zoomWindow([100 * DAY, 300 * DAY], 0.5, 0.5, ext);
  assert.deepEqual(out, [0, 400 * DAY]);
  assert.equal(zoomWindow([0, 10 * DAY], 100, 0.5, ext).reduce((a, b) => b - a), 7 * DAY, "at least a week");
  assert.deepEqual(zoomWindow([0, 500 * DAY], 0.01, 0.5, ext), ext, "at most the whole extent");
});

const items = [
  { id: 0, kind: "A", tags: ["x", "y"], attrs: { v: 1 } },
  { id: 1, kind: "A", tags: ["x"], attrs: { v: 2 } },
  { id: 2, kind: "B", tags: ["y"], attrs: { v: 9 } },
  { id: 3, kind: "B", tags: ["z"], attrs: { v: 8 } },
  { id: 4, kind: "B", tags: ["z"], attrs: { v: null } },
  { id: 5, kind: "A", tags: ["z"], attrs: { v: 10 } },
];

test("a summary counts kinds and tags and bins the attribute", () => {
  const s = summarise(items, new Set([0, 1, 2, 4]), { attr: "v", lo: 0, hi: 10, bins: 5, tags: 2 });
  assert.equal(s.count, 4);
  assert.deepEqual(s.kinds, [["A", 2], ["B", 2]]);
  assert.deepEqual(s.tags, [["x", 2], ["y", 2]]);
  assert.deepEqual(s.histogram.map((b) => b.n), [1, 1, 0, 0, 1], "a null is not binned");
  assert.deepEqual(histogram([10, 0, -3, 12], 0, 10, 2).map((b) => b.n), [2, 2], "the ends are clamped into the first and last bins");
});

test("compare ranks by Cohen's d and the two-proportion z-score, as stated", () => {
  const c = compare(items, [2, 3, 4], [{ key: "v", label: "V", unit: "" }], { minCount: 1 });
  assert.equal(c.nSel, 3);
  // Selection v = 9, 8 (mean 8.5, var 0.5); rest v = 1, 2, 10 (mean 13/3, var 24.33...).
  const pooled = Math.sqrt((1 * 0.5 + 2 * (73 / 3)) / 3);
  assert.ok(Math.abs(c.attributes[0].d - (8.5 - 13 / 3) / pooled) < 1e-12);
  // "kind: B" is in all three selected and none of the rest, "kind: A" the reverse: the
  // largest z-scores, of opposite signs.
  const p = 0.5, se = Math.sqrt(p * (1 - p) * (1 / 3 + 1 / 3));
  assert.deepEqual(c.tags.slice(0, 2).map((t) => [t.tag, Math.round(t.z * se * 1e9) / 1e9]), [["kind: A", -1], ["kind: B", 1]]);
  assert.ok(c.tags.every((t, i) => i === 0 || Math.abs(c.tags[i - 1].z) >= Math.abs(t.z)), "sorted by the size of z");
  assert.deepEqual(compare(items, [], []).attributes, [], "nothing selected, nothing to compare");
});

test("the frame rate survives a clock that jumps back, and a nonsense latency is not shown", () => {
  const m = new RateMeter(1000);
  for (let i = 0; i <= 30; i++) m.tick(1000 + (i * 1000) / 30);
  assert.ok(Math.abs(m.rate(2000) - 30) < 0.01);
  m.tick(10); // the clock went back
  m.tick(43);
  assert.ok(m.rate(43) > 0 && Number.isFinite(m.rate(43)));
  assert.equal(plausibleLatency(-1388), null);
  assert.equal(plausibleLatency(12), 12);
  assert.equal(plausibleLatency(NaN), null);
});

test("dates are read as ISO dates, two-digit-year mistakes a century back", () => {
  assert.equal(isoDate("Jun 12 1998"), "1998-06-12");
  assert.equal(isoDate("Dec 25 2046"), "1946-12-25");
  assert.equal(isoDate("12 June 1998"), null);
  assert.equal(isoDate(null), null);
});

test("the map's axes are the covariance's leading eigenvectors", () => {
  // Points along y = 2x: the first axis is (1, 2)/sqrt(5), explaining all of the variance.
  const rows = [-2, -1, 0, 1, 2].map((t) => [t, 2 * t]);
  const { axes, explained } = pca2(rows);
  assert.ok(Math.abs(axes[0][0] - 1 / Math.sqrt(5)) < 1e-9 && Math.abs(axes[0][1] - 2 / Math.sqrt(5)) < 1e-9);
  assert.ok(Math.abs(explained[0] - 1) < 1e-9);
});

test("data/items.json is what the build script makes from vega-datasets", () => {
  const movies = JSON.parse(readFileSync(new URL("../node_modules/vega-datasets/data/movies.json", import.meta.url), "utf8"));
  const rebuilt = JSON.stringify(build(movies)) + "\n";
  const shipped = readFileSync(new URL("../data/items.json", import.meta.url), "utf8");
  assert.equal(rebuilt, shipped, "run `node scripts/build-items.mjs` in web-demo/");
  const data = JSON.parse(shipped);
  assert.ok(data.items.length >= 3000);
  assert.ok(data.items.every((it, i) => it.id === i && /^\d{4}-\d{2}-\d{2}$/.test(it.date) && data.kinds.includes(it.kind)));
  assert.ok(data.items.every((it, i) => i === 0 || data.items[i - 1].date <= it.date), "sorted by date");
  assert.ok(data.items.at(-1).date < "2012", "no date from the future");
});

test("the vendored d3 is the one package-lock.json names", () => {
  const vendored = readFileSync(new URL("../vendor/d3.min.js", import.meta.url));
  const installed = readFileSync(new URL("../node_modules/d3/dist/d3.min.js", import.meta.url));
  assert.ok(vendored.equals(installed), "copy node_modules/d3/dist/d3.min.js to vendor/");
});
