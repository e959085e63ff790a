// explorer-core.js: the explorer's logic without the browser: paging and zooming a time window,
// summarising a selection, and what separates it from the rest. No DOM here, so Node's test
// runner covers it (test/explorer.test.mjs).

const DAY = 86400000;

/**
 * Move the time window `[t0, t1]` (ms) by `pages` of its own span, kept inside `extent`.
 * Returns the new window and `stop`: "start" or "end" when the data's end held it back.
 */
export function pageWindow([t0, t1], pages, [lo, hi]) {
  const span = t1 - t0;
  let a = t0 + pages * span;
  let stop = null;
  if (a < lo) { a = lo; stop = "start"; }
  if (a + span > hi) { a = Math.max(lo, hi - span); stop = "end"; }
  return { window: [a, a + span], stop };
}

/**
 * Scale the window by `factor` (>1 zooms in: a shorter span) around the time at `at` (0..1
 * across the window), so that that time stays where it is. The span stays between a week
 * and the whole extent.
 */
export function zoomWindow([t0, t1], factor, at, [lo, hi]) {
  const f = Math.min(Math.max(at, 0), 1);
  const pivot = t0 + f * (t1 - t0);
  const span = Math.min(Math.max((t1 - t0) / Math.max(factor, 1e-3), 7 * DAY), hi - lo);
  let a = pivot - f * span;
  a = Math.min(Math.max(a, lo), hi - span);
  return [a, a + span];
}

/** Equal-width histogram of the numbers in `values` (nulls skipped) over `[lo, hi]`. */
export function histogram(values, lo, hi, bins = 10) {
  const counts = new Array(bins).fill(0);
  const w = (hi - lo) / bins || 1;
  for (const v of values) {
    if (v == null || !Number.isFinite(v)) continue;
    counts[Math.min(bins - 1, Math.max(0, Math.floor((v - lo) / w)))]++;
  }
  return counts.map((n, i) => ({ x0: lo + i * w, x1: lo + (i + 1) * w, n }));
}

/** What a selection holds: its size, the count per kind, a histogram of `attr`, the most frequent tags. */
export function summarise(items, ids, { attr, lo, hi, bins = 10, tags = 5 } = {}) {
  const sel = [...ids].map((i) => items[i]).filter(Boolean);
  const kinds = new Map();
  const tagCount = new Map();
  for (const it of sel) {
    kinds.set(it.kind, (kinds.get(it.kind) ?? 0) + 1);
    for (const t of it.tags) tagCount.set(t, (tagCount.get(t) ?? 0) + 1);
  }
  const byCount = (a, b) => b[1] - a[1] || (a[0] < b[0] ? -1 : 1);
  return {
    count: sel.length,
    kinds: [...kinds].sort(byCount),
    histogram: attr ? histogram(sel.map((it) => it.attrs[attr]), lo, hi, bins) : [],
    tags: [...tagCount].sort(byCount).slice(0, tags),
  };
}

function meanSd(xs) {
  const n = xs.length;
  const mean = xs.reduce((s, v) => s + v, 0) / n;
  const variance = n > 1 ? xs.reduce((s, v) => s + (v - mean) ** 2, 0) / (n - 1) : 0;
  return { n, mean, variance };
}

/**
 * What separates the selection from the rest of the items.
 * - Each numeric attribute: the standardised mean difference (Cohen's d, the difference of
 *   the means over the pooled standard deviation), over the items that have a value.
 * - Each tag and kind: the two-proportion z-score, (p_sel - p_rest) / sqrt(p(1-p)(1/n_sel + 1/n_rest))
 *   with p the pooled proportion.
 * Both lists are sorted by the statistic's size, largest first; `limit` of each.
 */
export function compare(items, ids, attributes, { limit = 5, minCount = 3 } = {}) {
  const inSel = new Uint8Array(items.length);
  for (const i of ids) if (i >= 0 && i < items.length) inSel[i] = 1;
  const nSel = inSel.reduce((s, v) => s + v, 0);
  const nRest = items.length - nSel;
  if (nSel === 0 || nRest === 0) return { attributes: [], tags: [], nSel, nRest };
  const attrs = [];
  for (const a of attributes) {
    const s = [], r = [];
    items.forEach((it, i) => { const v = it.attrs[a.key]; if (v != null) (inSel[i] ? s : r).push(v); });
    if (s.length < 2 || r.length < 2) continue;
    const A = meanSd(s), B = meanSd(r);
    const pooled = Math.sqrt(((A.n - 1) * A.variance + (B.n - 1) * B.variance) / (A.n + B.n - 2));
    if (!(pooled > 0)) continue;
    attrs.push({ key: a.key, label: a.label, unit: a.unit, sel: A.mean, rest: B.mean, d: (A.mean - B.mean) / pooled, n: A.n });
  }
  const counts = new Map();
  items.forEach((it, i) => {
    for (const t of [`kind: ${it.kind}`, ...it.tags]) {
      const c = counts.get(t) ?? [0, 0];
      c[inSel[i] ? 0 : 1]++;
      counts.set(t, c);
    }
  });
  const tags = [];
  for (const [tag, [cs, cr]] of counts) {
    if (cs + cr < minCount) continue;
    const ps = cs / nSel, pr = cr / nRest, p = (cs + cr) / (nSel + nRest);
    const se = Math.sqrt(p * (1 - p) * (1 / nSel + 1 / nRest));
    if (!(se > 0)) continue;
    tags.push({ tag, sel: ps, rest: pr, z: (ps - pr) / se });
  }
  attrs.sort((x, y) => Math.abs(y.d) - Math.abs(x.d) || (x.key < y.key ? -1 : 1));
  tags.sort((x, y) => Math.abs(y.z) - Math.abs(x.z) || (x.tag < y.tag ? -1 : 1));
  return { attributes: attrs.slice(0, limit), tags: tags.slice(0, limit), nSel, nRest };
}

/** A clock-safe rate: events counted over the last `windowMs` of a monotonic clock. */
export class RateMeter {
  constructor(windowMs = 2000) { this.windowMs = windowMs; this.times = []; }
  tick(now) {
    const last = this.times.at(-1);
    // A clock that went back starts the count again.
    if (last !== undefined && now < last) this.times = [];
    this.times.push(now);
    while (this.times.length && now - this.times[0] > this.windowMs) this.times.shift();
  }
  rate(now) {
    while (this.times.length && now - this.times[0] > this.windowMs) this.times.shift();
    if (this.times.length < 2) return 0;
    const span = Math.max(now - this.times[0], this.times.at(-1) - this.times[0]);
    return span > 0 ? ((this.times.length - 1) * 1000) / span : 0;
  }
}

/** A latency worth showing: between 0 and 10 s (a clock that jumped gives nonsense). */
export function plausibleLatency(ms) {
  return Number.isFinite(ms) && ms >= 0 && ms < 10000 ? ms : null;
}
