// Build the explorer's dataset, data/items.json, from vega-datasets' movies.json (3201 films
// with release dates, genres, budgets, grosses and ratings; BSD-3-Clause, see data/README.md).
//   node scripts/build-items.mjs [OUT]     (from web-demo/, after npm ci; OUT defaults to data/items.json)
// Deterministic: the same input gives the same bytes (the tests rebuild it and compare).
import { readFileSync, writeFileSync } from "node:fs";
import { fileURLToPath } from "node:url";

const here = (p) => fileURLToPath(new URL(p, import.meta.url));
const SRC = here("../node_modules/vega-datasets/data/movies.json");
const VERSION = JSON.parse(readFileSync(here("../node_modules/vega-datasets/package.json"), "utf8")).version;

/** Genres folded into the explorer's lanes, the few small ones into "Other". */
const LANES = ["Drama", "Comedy", "Action", "Adventure", "Thriller", "Horror", "Romance", "Other"];
const LANE_OF = {
  Drama: "Drama", Comedy: "Comedy", "Black Comedy": "Comedy", Action: "Action", Adventure: "Adventure",
  "Thriller/Suspense": "Thriller", Horror: "Horror", "Romantic Comedy": "Romance",
};

/** The numeric attributes: key, label, unit, how to read it from a film, and whether the map uses its log. */
const ATTRS = [
  { key: "imdb", label: "IMDB rating", unit: "/10", get: (m) => m["IMDB Rating"], log: false },
  { key: "rt", label: "Rotten Tomatoes", unit: "%", get: (m) => m["Rotten Tomatoes Rating"], log: false },
  { key: "budget", label: "Budget", unit: "M$", get: (m) => mega(m["Production Budget"]), log: true },
  { key: "gross", label: "Worldwide gross", unit: "M$", get: (m) => mega(m["Worldwide Gross"]), log: true },
  { key: "runtime", label: "Running time", unit: "min", get: (m) => m["Running Time min"], log: false },
  { key: "votes", label: "IMDB votes", unit: "k", get: (m) => (m["IMDB Votes"] == null ? null : m["IMDB Votes"] / 1000), log: true },
];
const mega = (v) => (v == null ? null : v / 1e6);

const MONTHS = { Jan: 1, Feb: 2, Mar: 3, Apr: 4, May: 5, Jun: 6, Jul: 7, Aug: 8, Sep: 9, Oct: 10, Nov: 11, Dec: 12 };
/**
 * "Jun 12 1998" → "1998-06-12", or null. The source parsed two-digit years, so films from the
 * 1930s and 1940s carry 2030s and 2040s dates; no film in it is later than 2010, so a year past
 * 2012 is taken a century back.
 */
export function isoDate(s) {
  const m = /^([A-Z][a-z]{2}) (\d{2}) (\d{4})$/.exec(s ?? "");
  if (!m || !MONTHS[m[1]]) return null;
  let year = Number(m[3]);
  if (year > 2012) year -= 100;
  return `${year}-${String(MONTHS[m[1]]).padStart(2, "0")}-${m[2]}`;
}

const round = (v, d) => (v == null || !Number.isFinite(v) ? null : Math.round(v * 10 ** d) / 10 ** d);

/** The first two principal axes of the rows (already centred and scaled), by power iteration with deflation. */
export function pca2(rows) {
  const d = rows[0].length;
  const cov = Array.from({ length: d }, () => new Float64Array(d));
  for (const r of rows) for (let i = 0; i < d; i++) for (let j = 0; j < d; j++) cov[i][j] += (r[i] * r[j]) / rows.length;
  const total = cov.reduce((s, row, i) => s + row[i], 0);
  const axes = [], explained = [];
  for (let k = 0; k < 2; k++) {
    let v = new Float64Array(d).fill(1 / Math.sqrt(d));
    let lambda = 0;
    for (let it = 0; it < 500; it++) {
      const w = new Float64Array(d);
      for (let i = 0; i < d; i++) for (let j = 0; j < d; j++) w[i] += cov[i][j] * v[j];
      lambda = Math.hypot(...w);
      v = w.map((x) => x / lambda);
    }
    // Fix the sign: the largest loading positive.
    const big = v.reduce((b, x, i) => (Math.abs(x) > Math.abs(v[b]) ? i : b), 0);
    if (v[big] < 0) v = v.map((x) => -x);
    for (let i = 0; i < d; i++) for (let j = 0; j < d; j++) cov[i][j] -= lambda * v[i] * v[j];
    axes.push([...v]);
    explained.push(lambda / total);
  }
  return { axes, explained };
}

export function build(movies) {
  const films = movies
    .map((m) => ({ m, date: isoDate(m["Release Date"]) }))
    .filter((f) => f.date && f.m.Title != null)
    .sort((a, b) => (a.date < b.date ? -1 : a.date > b.date ? 1 : String(a.m.Title) < String(b.m.Title) ? -1 : 1));
  const raw = films.map(({ m }) => ATTRS.map((a) => a.get(m)));
  // The map's coordinates: each attribute (its log where skewed) standardised, a missing value at the mean.
  const mapped = raw.map((r) => r.map((v, i) => (v == null ? null : ATTRS[i].log ? Math.log10(Math.max(v, 1e-3)) : v)));
  const stats = ATTRS.map((_, i) => {
    const vs = mapped.map((r) => r[i]).filter((v) => v != null);
    const mean = vs.reduce((s, v) => s + v, 0) / vs.length;
    const sd = Math.sqrt(vs.reduce((s, v) => s + (v - mean) ** 2, 0) / vs.length) || 1;
    return { mean, sd };
  });
  const z = mapped.map((r) => r.map((v, i) => (v == null ? 0 : (v - stats[i].mean) / stats[i].sd)));
  const { axes, explained } = pca2(z);
  const items = films.map(({ m, date }, id) => {
    const attrs = {};
    ATTRS.forEach((a, i) => { attrs[a.key] = round(raw[id][i], a.key === "imdb" ? 1 : 2); });
    const tags = [m["MPAA Rating"], m["Creative Type"], m.Source, m.Distributor].filter((t) => t != null).map(String);
    const map = axes.map((ax) => round(ax.reduce((s, w, i) => s + w * z[id][i], 0), 3));
    return { id, date, kind: LANE_OF[m["Major Genre"]] ?? "Other", genre: m["Major Genre"] ?? null, title: String(m.Title), director: m.Director ?? null, attrs, tags, map };
  });
  return {
    source: {
      name: "movies.json from vega-datasets " + VERSION,
      url: "https://github.com/vega/vega-datasets",
      licence: "BSD-3-Clause",
    },
    kinds: LANES,
    attributes: ATTRS.map(({ key, label, unit }) => ({ key, label, unit })),
    map: { method: "PCA of the standardised attributes (log budget, gross and votes)", explained: explained.map((e) => round(e, 3)), axes: axes.map((a) => a.map((w) => round(w, 3))) },
    items,
  };
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const out = process.argv[2] ?? here("../data/items.json");
  const data = build(JSON.parse(readFileSync(SRC, "utf8")));
  writeFileSync(out, JSON.stringify(data) + "\n");
  console.log(`${data.items.length} items (${data.items[0].date} to ${data.items.at(-1).date}) → ${out}; map explains ${data.map.explained.map((e) => (e * 100).toFixed(0) + "%").join(" + ")}`);
}
