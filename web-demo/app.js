// The demo: a live view of what touchless sees and a Making Sense-style explorer of 3200
// films (data/items.json), driven by gestures alone. d3 (vendor/d3.min.js, the global `d3`)
// draws the scales and axes. State is kept in `window.demo` so the end-to-end tests can
// read it.
//
// Gesture positions are normalised to the interaction box; the explorer maps them onto its
// chart (#stage), so a user reaches every film whatever the page's layout.
import { TouchlessClient } from "./touchless-client.js";
import { HAND_BONES, projectJoint } from "./touchless-core.js";
import { compare, pageWindow, plausibleLatency, RateMeter, summarise, zoomWindow } from "./explorer-core.js";

const COLORS = ["#4f8cff", "#ff6b6b", "#2ec4b6", "#ffc914", "#b388ff", "#76b041"];
const color = (u) => COLORS[((u % COLORS.length) + COLORS.length) % COLORS.length];
const KIND_COLORS = ["#8fb4ff", "#ffb86b", "#ff7b7b", "#7fd4a8", "#c59bff", "#9aa5b8", "#ff9ed2", "#d8c96b"];
const $ = (s) => document.querySelector(s);
const YEAR = 365.25 * 86400000;
const MENU = ["Timeline", "Map", "Compare", "Summary", "Clear", "Close"];
const LEGEND = [
  ["swipe", "swipe", "a page in time"],
  ["zoom", "two fingers apart", "zoom"],
  ["window", "thumbs and index fingers", "select a window"],
  ["cursor", "thumb and index", "a cursor; thumb click selects"],
  ["push", "open-hand push", "the menu"],
  ["rotate", "turn the hand", "choose"],
  ["grasp", "grasp", "clear"],
];

const demo = (window.demo = {
  items: [], kinds: [], attributes: [], window: [0, 1], extent: [0, 1], scrolls: 0, stops: 0,
  view: "timeline", selections: new Map(), owner: null, selected: new Set(),
  menuOpen: false, menuChoice: 0, chosen: null, menuUser: null,
  gestures: [], counts: {}, frames: 0, connected: false, compared: null,
});
// Kept for the tests and any script: the span of the time window in years.
Object.defineProperty(demo, "scale", { get: () => (demo.window[1] - demo.window[0]) / YEAR });

// ---------- the dataset and the two views
const stage = $("#stage");
const tlSvg = d3.select("#timeline"), mapSvg = d3.select("#map");
const M = { left: 96, right: 14, top: 10, bottom: 28 };
let x = d3.scaleTime(), lane = d3.scaleBand(), mx = d3.scaleLinear(), my = d3.scaleLinear();
let dots = null, mapDots = null;
const itemTime = [];

async function loadItems() {
  const data = await (await fetch("data/items.json")).json();
  demo.items = data.items;
  demo.kinds = data.kinds;
  demo.attributes = data.attributes;
  for (const it of demo.items) itemTime[it.id] = Date.parse(it.date);
  demo.extent = [d3.min(itemTime) - YEAR / 4, d3.max(itemTime) + YEAR / 4];
  // Open on the densest stretch, a little before the latest films, so both swipes move it.
  const end = Date.parse("2004-01-01");
  demo.window = [end - 6 * YEAR, end];
  demo.initialWindow = [...demo.window];
  $("#credit").textContent = `Data: ${data.source.name} (${data.source.licence}).`;
  demo.mapInfo = data.map;
  buildTimeline();
  buildMap();
  resize();
  new ResizeObserver(resize).observe(stage);
}

// Each film's vertical place in its lane: a fixed jitter from its id, so dots do not stack.
const jitter = (id) => ((Math.sin(id * 12.9898) * 43758.5453) % 1 + 1) % 1;

function buildTimeline() {
  tlSvg.selectAll("*").remove();
  tlSvg.append("defs").append("clipPath").attr("id", "tl-clip").append("rect");
  tlSvg.append("g").attr("class", "lanes");
  tlSvg.append("g").attr("class", "axis");
  const g = tlSvg.append("g").attr("class", "plot").attr("clip-path", "url(#tl-clip)");
  dots = g.selectAll("circle").data(demo.items).join("circle").attr("class", "dot").attr("r", 3.2)
    .attr("fill", (d) => KIND_COLORS[demo.kinds.indexOf(d.kind)]);
  g.append("g").attr("class", "labels");
}

function buildMap() {
  mapSvg.selectAll("*").remove();
  mapSvg.append("g").attr("class", "axis x");
  mapSvg.append("g").attr("class", "axis y");
  const pc = (i) => `principal component ${i + 1} (${(100 * demo.mapInfo.explained[i]).toFixed(0)}% of the variance)`;
  mapSvg.append("text").attr("class", "lane-label xl").attr("text-anchor", "end").text(pc(0) + " →");
  mapSvg.append("text").attr("class", "lane-label yl").text("↑ " + pc(1));
  mapDots = mapSvg.append("g").selectAll("circle").data(demo.items).join("circle").attr("class", "dot").attr("r", 2.6)
    .attr("fill", (d) => KIND_COLORS[demo.kinds.indexOf(d.kind)]).attr("fill-opacity", 0.75);
}

function resize() {
  const w = stage.clientWidth, h = stage.clientHeight;
  x.range([M.left, w - M.right]);
  lane.domain(demo.kinds).range([M.top, h - M.bottom]).paddingInner(0.08);
  tlSvg.select("#tl-clip rect").attr("x", M.left).attr("y", 0).attr("width", Math.max(0, w - M.left - M.right)).attr("height", h);
  tlSvg.select(".lanes").selectAll("g").data(demo.kinds).join((en) => {
    const g = en.append("g");
    g.append("rect").attr("class", (d, i) => "lane-band" + (i % 2 ? " odd" : ""));
    g.append("text").attr("class", "lane-label").attr("x", 8).text((d) => d);
    return g;
  }).call((g) => {
    g.select("rect").attr("x", M.left).attr("width", Math.max(0, w - M.left - M.right)).attr("y", (d) => lane(d)).attr("height", lane.bandwidth());
    g.select("text").attr("y", (d) => lane(d) + lane.bandwidth() / 2 + 4);
  });
  dots.attr("cy", (d) => lane(d.kind) + (0.12 + 0.76 * jitter(d.id)) * lane.bandwidth());
  const ext = d3.extent(demo.items, (d) => d.map[0]), eyt = d3.extent(demo.items, (d) => d.map[1]);
  mx.domain(ext).nice().range([48, w - 16]);
  my.domain(eyt).nice().range([h - 28, 12]);
  mapSvg.select(".axis.x").attr("transform", `translate(0,${h - 28})`).call(d3.axisBottom(mx).ticks(Math.max(2, w / 120)));
  mapSvg.select(".axis.y").attr("transform", "translate(48,0)").call(d3.axisLeft(my).ticks(Math.max(2, h / 80)));
  mapDots.attr("cx", (d) => mx(d.map[0])).attr("cy", (d) => my(d.map[1]));
  mapSvg.select(".xl").attr("x", w - 20).attr("y", h - 34);
  mapSvg.select(".yl").attr("x", 56).attr("y", 24);
  layout(false);
}

/** Redraw the timeline for the current window; `animate` for a page turn. */
function layout(animate = true) {
  x.domain(demo.window.map((t) => new Date(t)));
  const w = stage.clientWidth, h = stage.clientHeight;
  const axis = d3.axisBottom(x).ticks(Math.max(2, Math.floor((w - M.left) / 110)));
  const t = animate ? tlSvg.transition().duration(350) : tlSvg;
  (animate ? tlSvg.select(".axis").transition(t) : tlSvg.select(".axis")).attr("transform", `translate(0,${h - M.bottom})`).call(axis);
  (animate ? dots.transition(t) : dots).attr("cx", (d) => x(itemTime[d.id]));
  drawLabels();
  const [a, b] = demo.window.map((v) => new Date(v));
  const fmt = d3.timeFormat("%b %Y");
  $("#range").textContent = `${fmt(a)} – ${fmt(b)} · ${visible().length} films`;
  stage.dataset.span = ((demo.window[1] - demo.window[0]) / YEAR).toFixed(3);
}

const visible = () => demo.items.filter((d) => itemTime[d.id] >= demo.window[0] && itemTime[d.id] <= demo.window[1]);

// Titles once few enough films are in view to read them.
function drawLabels() {
  const shown = visible();
  const few = shown.length <= 60 ? shown : [];
  tlSvg.select(".labels").selectAll("text").data(few, (d) => d.id).join("text").attr("class", "title-label")
    .attr("x", (d) => x(itemTime[d.id]) + 6).attr("y", (d) => lane(d.kind) + (0.12 + 0.76 * jitter(d.id)) * lane.bandwidth() + 4)
    .text((d) => d.title);
}

// Only the films whose owner changed are restyled: a window dragged over thousands of films
// stays cheap.
let shownOwner = new Map();
function markSelected() {
  const owner = new Map();
  for (const [u, s] of demo.selections) for (const id of s) owner.set(id, u);
  const changed = new Set();
  for (const [id, u] of owner) if (shownOwner.get(id) !== u) changed.add(id);
  for (const id of shownOwner.keys()) if (!owner.has(id)) changed.add(id);
  shownOwner = owner;
  for (const [sel, r] of [[dots, 3.2], [mapDots, 2.6]]) {
    const nodes = sel.nodes();
    for (const id of changed) {
      const n = nodes[id];
      const u = owner.get(id);
      n.classList.toggle("sel", u !== undefined);
      if (u === undefined) { n.removeAttribute("stroke"); n.setAttribute("r", r); } else { n.setAttribute("stroke", color(u)); n.setAttribute("r", 5); n.parentNode.appendChild(n); }
    }
  }
}

// Selection changes are drawn once per animation frame, however many events came.
let redrawPending = false;
function drawSelection() {
  if (!redrawPending) return;
  redrawPending = false;
  markSelected();
  renderSummary();
  if (demo.compared) renderCompare();
}
function scheduleSelectionDraw() {
  if (redrawPending) return;
  redrawPending = true;
  requestAnimationFrame(drawSelection);
}
/** Draw pending selection and zoom changes now (the tests read the page right after it). */
demo.flush = () => { drawSelection(); drawZoom(); };

function detail(text) { $("#detail").textContent = text; }

function flashEdge(side) {
  const e = $("#edge");
  e.style.left = side === "start" ? `${M.left}px` : "";
  e.style.right = side === "end" ? `${M.right}px` : "";
  e.classList.add("show");
  requestAnimationFrame(() => requestAnimationFrame(() => e.classList.remove("show")));
}

function page(pages) {
  if (demo.view !== "timeline") showView("timeline");
  const { window: w, stop } = pageWindow(demo.window, pages, demo.extent);
  const moved = w[0] !== demo.window[0];
  demo.window = w;
  if (moved) demo.scrolls++;
  layout();
  if (stop) {
    demo.stops++;
    flashEdge(stop);
    const year = new Date(stop === "start" ? demo.extent[0] : demo.extent[1]).getFullYear();
    detail(stop === "start" ? `The start of the data (${year + 1}): nothing earlier` : `The end of the data (${year}): nothing later`);
  } else {
    detail(pages > 0 ? "Swipe: a page later" : "Swipe: a page earlier");
  }
}

function showView(v) {
  demo.view = v;
  $("#timeline").toggleAttribute("hidden", v !== "timeline");
  $("#map").toggleAttribute("hidden", v !== "map");
  $("#tab-timeline").classList.toggle("on", v === "timeline");
  $("#tab-map").classList.toggle("on", v === "map");
  $("#range").style.visibility = v === "timeline" ? "visible" : "hidden";
}
$("#tab-timeline").addEventListener("click", () => showView("timeline"));
$("#tab-map").addEventListener("click", () => showView("map"));

// ---------- selections, one per user
const stageBox = () => stage.getBoundingClientRect();
const toStage = (p) => { const r = stageBox(); return [p[0] * r.width, p[1] * r.height]; };
const itemXY = (d) => (demo.view === "map" ? [mx(d.map[0]), my(d.map[1])] : [x(itemTime[d.id]), lane(d.kind) + (0.12 + 0.76 * jitter(d.id)) * lane.bandwidth()]);
const onScreen = (d) => demo.view === "map" || (itemTime[d.id] >= demo.window[0] && itemTime[d.id] <= demo.window[1]);

function setSelection(user, ids) {
  demo.selections.set(user, new Set(ids));
  demo.owner = user;
  demo.selected = demo.selections.get(user);
  scheduleSelectionDraw();
}

function clearSelection(user) {
  demo.selections.delete(user);
  if (demo.owner === user) {
    demo.owner = demo.selections.size ? [...demo.selections.keys()].at(-1) : null;
    demo.selected = demo.owner === null ? new Set() : demo.selections.get(demo.owner);
  }
  scheduleSelectionDraw();
}

const rectEl = $("#window-rect");
function selectInRect(user, r) {
  const [x0, y0] = toStage([r[0], r[1]]), [x1, y1] = toStage([r[0] + r[2], r[1] + r[3]]);
  Object.assign(rectEl.style, { display: "block", left: `${x0}px`, top: `${y0}px`, width: `${x1 - x0}px`, height: `${y1 - y0}px`, borderColor: color(user) });
  const ids = demo.items.filter((d) => { if (!onScreen(d)) return false; const [px, py] = itemXY(d); return px >= x0 && px <= x1 && py >= y0 && py <= y1; }).map((d) => d.id);
  setSelection(user, ids);
}

function nearestItem(px, py, within = 14) {
  let best = null, bd = within * within;
  for (const d of demo.items) {
    if (!onScreen(d)) continue;
    const [ix, iy] = itemXY(d);
    const dd = (ix - px) ** 2 + (iy - py) ** 2;
    if (dd < bd) { bd = dd; best = d; }
  }
  return best;
}

// ---------- the side panel: summary and compare
function renderSummary() {
  const box = $("#summary");
  const ids = demo.selected;
  if (!ids.size) {
    box.innerHTML = '<p class="dim">Nothing selected.</p>';
    box.dataset.count = "0";
    return;
  }
  const s = summarise(demo.items, ids, { attr: "imdb", lo: 1, hi: 10, bins: 9, tags: 5 });
  box.dataset.count = String(s.count);
  const max = Math.max(...s.kinds.map((k) => k[1]));
  const bars = (rows) => `<ul class="bars">${rows.map(([k, n]) => `<li><span>${esc(k)}</span><span class="bar-fill" style="width:${(100 * n) / max}%"></span><span class="n">${n}</span></li>`).join("")}</ul>`;
  box.innerHTML = `<p class="head"><b class="count">${s.count}</b> films selected by <b style="color:${color(demo.owner)}">user ${demo.owner}</b></p>`
    + bars(s.kinds) + '<h3>IMDB rating</h3><svg id="hist"></svg><h3>Most frequent tags</h3>'
    + `<ul class="bars tags">${s.tags.map(([t, n]) => `<li><span>${esc(t)}</span><span class="bar-fill" style="width:${(100 * n) / s.count}%"></span><span class="n">${n}</span></li>`).join("")}</ul>`;
  drawHistogram(s.histogram);
}

function drawHistogram(bins) {
  const svg = d3.select("#hist");
  const w = svg.node().clientWidth || 240, h = 110;
  const hx = d3.scaleLinear().domain([bins[0].x0, bins.at(-1).x1]).range([36, w - 10]);
  const hy = d3.scaleLinear().domain([0, d3.max(bins, (b) => b.n) || 1]).nice().range([h - 20, 6]);
  svg.append("g").selectAll("rect").data(bins).join("rect").attr("x", (b) => hx(b.x0) + 1).attr("width", (b) => Math.max(0, hx(b.x1) - hx(b.x0) - 2))
    .attr("y", (b) => hy(b.n)).attr("height", (b) => hy(0) - hy(b.n));
  svg.append("g").attr("class", "axis").attr("transform", `translate(0,${h - 20})`).call(d3.axisBottom(hx).ticks(5));
  svg.append("g").attr("class", "axis").attr("transform", "translate(36,0)").call(d3.axisLeft(hy).ticks(3));
}

const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);

function renderCompare() {
  const box = $("#compare");
  const c = compare(demo.items, demo.selected, demo.attributes, { limit: 4 });
  demo.compared = c;
  if (!c.nSel) {
    box.innerHTML = '<p class="dim">Select some films first.</p>';
    return;
  }
  const f = (v, u) => `${v.toFixed(v >= 100 ? 0 : 1)}${u === "%" ? "%" : ""}`;
  box.innerHTML = `<p class="dim">${c.nSel} selected against the other ${c.nRest}. Attributes by Cohen's d (difference of means over the pooled SD); tags by the two-proportion z-score.</p>`
    + `<table class="cmp attrs"><tr><th>attribute</th><th>sel.</th><th>rest</th><th>d</th></tr>${c.attributes.map((a) => `<tr><td>${esc(a.label)}</td><td>${f(a.sel, a.unit)}</td><td>${f(a.rest, a.unit)}</td><td class="stat">${a.d.toFixed(2)}</td></tr>`).join("")}</table>`
    + `<table class="cmp tags"><tr><th>tag</th><th>sel.</th><th>rest</th><th>z</th></tr>${c.tags.map((t) => `<tr><td>${esc(t.tag)}</td><td>${(100 * t.sel).toFixed(0)}%</td><td>${(100 * t.rest).toFixed(0)}%</td><td class="stat">${t.z.toFixed(1)}</td></tr>`).join("")}</table>`;
}

// ---------- the polar menu
const menu = $("#menu");
function drawMenu() {
  const r = menu.clientWidth / 2 - 40;
  menu.innerHTML = '<div class="hub"></div>' + MENU.map((m, i) => {
    const a = (i / MENU.length) * 2 * Math.PI - Math.PI / 2;
    return `<div class="slice${i === demo.menuChoice ? " chosen" : ""}" data-control style="transform: translate(${Math.cos(a) * r}px, ${Math.sin(a) * r}px)">${m}</div>`;
  }).join("");
}

function openMenu(pos, user) {
  const b = stageBox();
  // As large as the chart allows, up to 340 px, and wholly inside it.
  const size = Math.max(160, Math.min(340, b.width - 16, b.height - 16));
  const [px, py] = toStage(pos);
  Object.assign(menu.style, {
    width: `${size}px`, height: `${size}px`,
    left: `${Math.min(Math.max(px - size / 2, 8), b.width - size - 8)}px`,
    top: `${Math.min(Math.max(py - size / 2, 8), b.height - size - 8)}px`,
  });
  demo.menuOpen = true;
  demo.menuUser = user;
  demo.menuChoice = 0;
  menu.classList.add("open");
  menu.setAttribute("aria-hidden", "false");
  drawMenu();
  detail("Menu: turn your hand to choose, push a finger to confirm, grasp to close");
}

function closeMenu() { demo.menuOpen = false; menu.classList.remove("open"); menu.setAttribute("aria-hidden", "true"); }

/** Carry out a menu choice (also what the tests call after a real selection). */
demo.choose = (name) => {
  demo.chosen = name;
  closeMenu();
  switch (name) {
    case "Timeline": showView("timeline"); break;
    case "Map": showView("map"); break;
    case "Compare": renderCompare(); break;
    case "Summary": renderSummary(); break;
    case "Clear": if (demo.owner !== null) clearSelection(demo.owner); break;
    default: break;
  }
  detail(`Chose “${name}”`);
};
demo.openMenu = openMenu;

// ---------- cursors, one per user, with the user's number
const cursors = new Map();
function cursorEl(user) {
  let el = cursors.get(user);
  if (!el) {
    el = document.createElement("div");
    el.className = "cursor";
    el.dataset.user = String(user);
    el.style.borderColor = color(user);
    el.innerHTML = `<span style="background:${color(user)}">${user}</span>`;
    $("#cursors").appendChild(el);
    cursors.set(user, el);
  }
  return el;
}
/** Place a user's cursor at a normalised position, the whole ring inside the chart. */
function placeCursor(user, p, active) {
  const b = stageBox();
  const [px, py] = toStage(p);
  const el = cursorEl(user);
  el.style.display = "block";
  el.style.left = `${Math.min(Math.max(px, 19), b.width - 19)}px`;
  el.style.top = `${Math.min(Math.max(py, 19), b.height - 19)}px`;
  el.classList.toggle("active", active);
  el.lastSeen = performance.now();
}

// ---------- gestures
const legend = $("#legend");
legend.innerHTML = LEGEND.map(([k, how, what]) => `<li data-kind="${k}"><b>${how}</b> ${what}</li>`).join("");

function logGesture(e) {
  demo.gestures.push(e);
  if (demo.gestures.length > 500) demo.gestures.shift();
  demo.counts[e.kind] = (demo.counts[e.kind] ?? 0) + 1;
  legend.querySelector(`[data-kind="${e.kind}"]`)?.classList.add("used");
  if (e.phase === "update") return;
  const li = document.createElement("li");
  const what = e.direction ?? e.shape ?? e.letter ?? "";
  li.innerHTML = `<b>${e.kind}</b> ${what} <span style="color:${color(e.user)}">user ${e.user}</span> ${e.phase === "instant" ? "" : e.phase}`;
  const log = $("#log");
  log.prepend(li);
  // Only whole entries: drop those the box cannot show in full.
  while (log.children.length > 1 && log.lastElementChild.offsetTop + log.lastElementChild.offsetHeight > log.offsetTop + log.clientHeight) log.lastElementChild.remove();
  while (log.children.length > 12) log.lastElementChild.remove();
}

const tl = new TouchlessClient({ channels: ["hands", "touches", "gestures", "preview"] });
tl.addEventListener("open", () => { demo.connected = true; const c = $("#conn"); c.textContent = "connected"; c.className = "pill on"; });
tl.addEventListener("close", () => { demo.connected = false; const c = $("#conn"); c.textContent = "reconnecting…"; c.className = "pill off"; });
tl.addEventListener("gesture", (ev) => logGesture(ev.detail));
tl.addEventListener("swipeleft", () => page(1));
tl.addEventListener("swiperight", () => page(-1));

// Two-handed zoom: time scales around the midpoint between the zooming hands.
let zoom0 = null, zoomDrawPending = false;
function drawZoom() {
  if (!zoomDrawPending) return;
  zoomDrawPending = false;
  layout(false);
}
const lastTouches = new Map();
function handsMidpoint(handIds) {
  const xs = [];
  for (const t of lastTouches.values()) if (handIds?.includes(t.hand)) xs.push(t.x);
  return xs.length ? d3.mean(xs) : 0.5;
}
tl.addEventListener("zoomstart", (ev) => {
  if (demo.view !== "timeline") showView("timeline");
  const b = stageBox();
  const at = (handsMidpoint(ev.detail.hands) * b.width - M.left) / Math.max(1, b.width - M.left - M.right);
  zoom0 = { window: demo.window, at };
  demo.zoomAt = at;
});
function zoomTo(e, final) {
  if (!zoom0) return;
  demo.window = zoomWindow(zoom0.window, e.scale ?? 1, zoom0.at, demo.extent);
  // Redrawn once per animation frame, however many zoom events came.
  if (!zoomDrawPending) { zoomDrawPending = true; requestAnimationFrame(drawZoom); }
  if (final) { detail(`Zoom: ${demo.scale.toFixed(1)} years in view`); zoom0 = null; }
}
tl.addEventListener("zoommove", (ev) => zoomTo(ev.detail, false));
tl.addEventListener("zoomend", (ev) => zoomTo(ev.detail, true));

tl.addEventListener("windowstart", (ev) => ev.detail.rect && selectInRect(ev.detail.user, ev.detail.rect));
tl.addEventListener("windowmove", (ev) => ev.detail.rect && selectInRect(ev.detail.user, ev.detail.rect));
tl.addEventListener("windowend", (ev) => { rectEl.style.display = "none"; detail(`User ${ev.detail.user}: ${demo.selections.get(ev.detail.user)?.size ?? 0} films selected`); });

let rotBase = 0;
tl.addEventListener("pushopen", (ev) => openMenu(ev.detail.position ?? [0.5, 0.5], ev.detail.user));
tl.addEventListener("rotatestart", () => { rotBase = demo.menuChoice; });
tl.addEventListener("rotatemove", (ev) => {
  if (!demo.menuOpen) return;
  const steps = Math.round(-(ev.detail.angle ?? 0) / 30);
  demo.menuChoice = (((rotBase + steps) % MENU.length) + MENU.length) % MENU.length;
  drawMenu();
});
tl.addEventListener("pushpoint", () => { if (demo.menuOpen) demo.choose(MENU[demo.menuChoice]); });
tl.addEventListener("grasp", (ev) => { if (demo.menuOpen) closeMenu(); clearSelection(ev.detail.user); detail(`Grasp: user ${ev.detail.user}'s selection cleared`); });

tl.addEventListener("cursorstart", (ev) => ev.detail.position && placeCursor(ev.detail.user, ev.detail.position, true));
tl.addEventListener("cursormove", (ev) => ev.detail.position && placeCursor(ev.detail.user, ev.detail.position, true));
tl.addEventListener("cursorend", (ev) => cursors.get(ev.detail.user)?.classList.remove("active"));
tl.addEventListener("select", (ev) => {
  const [px, py] = toStage(ev.detail.position ?? [0.5, 0.5]);
  const d = nearestItem(px, py);
  if (!d) return;
  const u = ev.detail.user;
  const s = new Set(demo.selections.get(u) ?? []);
  s.has(d.id) ? s.delete(d.id) : s.add(d.id);
  setSelection(u, s);
  detail(`${d.title} (${d.date.slice(0, 4)}, ${d.genre ?? d.kind}${d.director ? ", " + d.director : ""}): IMDB ${d.attrs.imdb ?? "–"}`);
});
// Between cursor gestures each user's cursor follows that user's touches.
tl.addEventListener("touches", (ev) => {
  const byUser = new Map();
  for (const t of ev.detail.touches) {
    if (t.phase === "up") { lastTouches.delete(t.id); continue; }
    lastTouches.set(t.id, t);
    const a = byUser.get(t.user) ?? [];
    a.push(t);
    byUser.set(t.user, a);
  }
  for (const [u, ts] of byUser) {
    const el = cursors.get(u);
    if (el?.classList.contains("active")) continue;
    placeCursor(u, [d3.mean(ts, (t) => t.x), d3.mean(ts, (t) => t.y)], false);
  }
});
// A cursor whose user has gone hides.
setInterval(() => {
  const now = performance.now();
  for (const el of cursors.values()) if (now - (el.lastSeen ?? 0) > 1500) { el.style.display = "none"; el.classList.remove("active"); }
}, 500);

// ---------- live view
const canvas = $("#view"), ctx = canvas.getContext("2d");
const previewCanvas = document.createElement("canvas");
let havePreview = false, sourceSize = [320, 240], intr = null;
const trails = new Map();
let hands = [];
tl.addEventListener("hello", (ev) => { const s = ev.detail.sources?.[0]; if (s) { sourceSize = [s.width, s.height]; intr = s; } });
// Joints (MediaPipe order, mm in the camera frame) → pixels through the source's intrinsics.
function drawJoints(joints, sx, sy, c) {
  const px = joints.map((p) => projectJoint(p, intr));
  ctx.strokeStyle = c; ctx.lineWidth = 3;
  for (const [a, b] of HAND_BONES) {
    if (!px[a] || !px[b]) continue;
    ctx.beginPath(); ctx.moveTo(px[a][0] * sx, px[a][1] * sy); ctx.lineTo(px[b][0] * sx, px[b][1] * sy); ctx.stroke();
  }
  ctx.fillStyle = "#fff";
  for (const p of px) if (p) { ctx.beginPath(); ctx.arc(p[0] * sx, p[1] * sy, 3.5, 0, 7); ctx.fill(); }
}
// The preview drawn at its own resolution into its own canvas, then scaled once with smoothing.
tl.addEventListener("preview", (ev) => {
  const m = ev.detail;
  if (previewCanvas.width !== m.width || previewCanvas.height !== m.height) { previewCanvas.width = m.width; previewCanvas.height = m.height; }
  const pctx = previewCanvas.getContext("2d");
  const img = pctx.createImageData(m.width, m.height);
  for (let i = 0; i < m.depth.length; i++) {
    const v = m.depth[i];
    img.data[4 * i] = v * 0.55; img.data[4 * i + 1] = v * 0.7; img.data[4 * i + 2] = v; img.data[4 * i + 3] = 255;
  }
  pctx.putImageData(img, 0, 0);
  havePreview = true;
});
const fps = new RateMeter(2000);
const lat = [];
tl.addEventListener("hands", (ev) => {
  hands = ev.detail.hands;
  // Frame left the engine → drawn here (one clock when the browser runs on the server's machine).
  const l = plausibleLatency(ev.detail.wall_ms ? Date.now() - ev.detail.wall_ms : NaN);
  if (l !== null) { lat.push(l); if (lat.length > 30) lat.shift(); }
  demo.frames++;
  fps.tick(performance.now());
  for (const h of hands) for (const t of h.tips) {
    const tr = trails.get(t.id) ?? [];
    tr.push(t.px);
    if (tr.length > 10) tr.shift();
    trails.set(t.id, tr);
  }
  if (trails.size > 200) trails.clear();
  $("#users").textContent = new Set(hands.map((h) => h.user)).size;
});
setInterval(() => {
  $("#fps").textContent = fps.rate(performance.now()).toFixed(0);
  demo.latencyMs = lat.length ? d3.median(lat) : null;
  $("#latency").textContent = demo.latencyMs === null ? "–" : demo.latencyMs.toFixed(0);
}, 1000);
setInterval(async () => {
  try {
    const s = await (await fetch("/api/status")).json();
    $("#engine").textContent = (s.sources?.[0]?.engine_ms ?? 0).toFixed(2);
  } catch { /* server restarting */ }
}, 2000);

// The canvas's backing store follows its size on screen, so lines and dots stay sharp.
function fitCanvas() {
  const r = canvas.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(r.width * dpr)), h = Math.max(1, Math.round(r.height * dpr));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
}
function draw() {
  fitCanvas();
  const [w, h] = [canvas.width, canvas.height];
  ctx.fillStyle = "#000";
  ctx.fillRect(0, 0, w, h);
  ctx.save();
  // Mirror, so that the view is what the user sees in a mirror.
  ctx.translate(w, 0);
  ctx.scale(-1, 1);
  if (havePreview) { ctx.imageSmoothingEnabled = true; ctx.imageSmoothingQuality = "high"; ctx.drawImage(previewCanvas, 0, 0, w, h); }
  const sx = w / sourceSize[0], sy = h / sourceSize[1], k = w / 640;
  for (const hand of hands) drawHand(hand, sx, sy, k);
  ctx.restore();
  requestAnimationFrame(draw);
}
function drawHand(hand, sx, sy, k) {
  const c = color(hand.user);
  for (const t of hand.tips) {
    const tr = trails.get(t.id);
    if (tr && tr.length > 1) {
      ctx.strokeStyle = c; ctx.globalAlpha = 0.5; ctx.lineWidth = 3 * k; ctx.beginPath();
      tr.forEach((p, i) => (i ? ctx.lineTo(p[0] * sx, p[1] * sy) : ctx.moveTo(p[0] * sx, p[1] * sy)));
      ctx.stroke(); ctx.globalAlpha = 1;
    }
    ctx.strokeStyle = c; ctx.lineWidth = 2 * k; ctx.beginPath();
    ctx.moveTo(hand.palm_px[0] * sx, hand.palm_px[1] * sy); ctx.lineTo(t.px[0] * sx, t.px[1] * sy); ctx.stroke();
    ctx.fillStyle = "#fff"; ctx.beginPath(); ctx.arc(t.px[0] * sx, t.px[1] * sy, 6 * k, 0, 7); ctx.fill();
  }
  if (Array.isArray(hand.joints) && hand.joints.length === 21) drawJoints(hand.joints, sx, sy, c);
  ctx.fillStyle = c; ctx.beginPath(); ctx.arc(hand.palm_px[0] * sx, hand.palm_px[1] * sy, 12 * k, 0, 7); ctx.fill();
}
requestAnimationFrame(draw);
loadItems();
