// The demo: a live view of what touchless sees and a Making Sense-style explorer driven by
// gestures alone. State is kept in `window.demo` (and mirrored in data attributes) so that
// the end-to-end tests can read it.
import { TouchlessClient } from "./touchless-client.js";
import { HAND_BONES, projectJoint } from "./touchless-core.js";

const COLORS = ["#4f8cff", "#ff6b6b", "#2ec4b6", "#ffc914", "#b388ff", "#76b041"];
const color = (u) => COLORS[u % COLORS.length];
const $ = (s) => document.querySelector(s);

const demo = (window.demo = {
  offset: 0, scale: 1, selected: new Set(), menuOpen: false, menuChoice: 0, chosen: null,
  gestures: [], counts: {}, items: [], frames: 0, connected: false, scrolls: 0,
});
const MENU = ["Open", "Share", "Tag", "Compare", "Info", "Close"];

// ---------- explorer
const track = $("#track");
async function loadItems() {
  demo.items = await (await fetch("data/items.json")).json();
  track.innerHTML = "";
  for (const it of demo.items) {
    const el = document.createElement("div");
    el.className = "item";
    el.dataset.id = it.id;
    el.innerHTML = `<img alt="" src="${it.image}"><div class="meta"><div class="title">${it.title}</div><div class="date">${it.date} · ${it.kind}</div></div>`;
    track.appendChild(el);
  }
  layout();
}
let lastOffset = 0;
function layout() {
  const maxOff = Math.max(0, demo.items.length - 2);
  demo.offset = Math.min(Math.max(demo.offset, 0), maxOff);
  if (demo.offset !== lastOffset) demo.scrolls++;
  lastOffset = demo.offset;
  demo.scale = Math.min(Math.max(demo.scale, 0.4), 2.5);
  const step = 258 * demo.scale;
  track.style.transform = `translate(${-demo.offset * step}px, -50%) scale(${demo.scale})`;
  const tl = $("#timeline");
  tl.dataset.offset = demo.offset;
  tl.dataset.scale = demo.scale.toFixed(3);
  for (const el of track.children) el.classList.toggle("selected", demo.selected.has(Number(el.dataset.id)));
}
const area = () => $(".explorer").getBoundingClientRect();
const toArea = (p) => { const r = area(); return [r.left + p[0] * r.width, r.top + p[1] * r.height]; };
function itemAt(x, y) {
  for (const el of track.children) {
    const b = el.getBoundingClientRect();
    if (x >= b.left && x <= b.right && y >= b.top && y <= b.bottom) return el;
  }
  return null;
}
function detail(text) { $("#detail").textContent = text; }

function logGesture(e) {
  demo.gestures.push(e);
  demo.counts[e.kind] = (demo.counts[e.kind] ?? 0) + 1;
  if (e.phase === "update") return;
  const li = document.createElement("li");
  const what = e.direction ?? e.shape ?? e.letter ?? "";
  li.innerHTML = `<b>${e.kind}</b> ${what} <span style="color:${color(e.user)}">user ${e.user}</span> ${e.phase === "instant" ? "" : e.phase}`;
  const log = $("#log");
  log.prepend(li);
  while (log.children.length > 6) log.lastChild.remove();
}

const tl = new TouchlessClient({ channels: ["hands", "touches", "gestures", "preview"] });
tl.addEventListener("open", () => { demo.connected = true; const c = $("#conn"); c.textContent = "connected"; c.className = "pill on"; });
tl.addEventListener("close", () => { demo.connected = false; const c = $("#conn"); c.textContent = "reconnecting…"; c.className = "pill off"; });
tl.addEventListener("gesture", (ev) => logGesture(ev.detail));
tl.addEventListener("swipeleft", () => { demo.offset += 3; layout(); detail("Swipe: later items"); });
tl.addEventListener("swiperight", () => { demo.offset -= 3; layout(); detail("Swipe: earlier items"); });
let zoomBase = 1;
tl.addEventListener("zoomstart", () => { zoomBase = demo.scale; });
tl.addEventListener("zoommove", (ev) => { demo.scale = zoomBase * (ev.detail.scale ?? 1); layout(); });
tl.addEventListener("zoomend", (ev) => { demo.scale = zoomBase * (ev.detail.scale ?? 1); layout(); detail(`Zoom ×${demo.scale.toFixed(2)}`); });
const rectEl = $("#window-rect");
function showRect(r) {
  const [x0, y0] = toArea([r[0], r[1]]), [x1, y1] = toArea([r[0] + r[2], r[1] + r[3]]);
  const a = area();
  Object.assign(rectEl.style, { display: "block", left: `${x0 - a.left}px`, top: `${y0 - a.top}px`, width: `${x1 - x0}px`, height: `${y1 - y0}px` });
  return [x0, y0, x1, y1];
}
function selectInRect(r) {
  const [x0, y0, x1, y1] = showRect(r);
  demo.selected.clear();
  for (const el of track.children) {
    const b = el.getBoundingClientRect();
    if (b.right >= x0 && b.left <= x1 && b.bottom >= y0 && b.top <= y1) demo.selected.add(Number(el.dataset.id));
  }
  layout();
}
tl.addEventListener("windowstart", (ev) => ev.detail.rect && selectInRect(ev.detail.rect));
tl.addEventListener("windowmove", (ev) => ev.detail.rect && selectInRect(ev.detail.rect));
tl.addEventListener("windowend", () => { rectEl.style.display = "none"; detail(`${demo.selected.size} items selected`); });

const menu = $("#menu");
function drawMenu() {
  menu.innerHTML = '<div class="hub"></div>' + MENU.map((m, i) => {
    const a = (i / MENU.length) * 2 * Math.PI - Math.PI / 2;
    return `<div class="slice${i === demo.menuChoice ? " chosen" : ""}" style="transform: translate(${Math.cos(a) * 130}px, ${Math.sin(a) * 130}px)">${m}</div>`;
  }).join("");
}
let rotBase = 0;
tl.addEventListener("pushopen", (ev) => {
  const [x, y] = toArea(ev.detail.position ?? [0.5, 0.5]);
  const a = area();
  menu.style.left = `${Math.min(Math.max(x - a.left, 190), a.width - 190)}px`;
  menu.style.top = `${Math.min(Math.max(y - a.top, 190), a.height - 190)}px`;
  demo.menuOpen = true;
  demo.menuChoice = 0;
  menu.classList.add("open");
  menu.setAttribute("aria-hidden", "false");
  drawMenu();
  detail("Menu: rotate your hand to choose, push a finger to confirm, grasp to close");
});
tl.addEventListener("rotatestart", () => { rotBase = demo.menuChoice; });
tl.addEventListener("rotatemove", (ev) => {
  if (!demo.menuOpen) return;
  const steps = Math.round(-(ev.detail.angle ?? 0) / 30);
  demo.menuChoice = (((rotBase + steps) % MENU.length) + MENU.length) % MENU.length;
  drawMenu();
});
tl.addEventListener("pushpoint", () => {
  if (!demo.menuOpen) return;
  demo.chosen = MENU[demo.menuChoice];
  detail(`Chose “${demo.chosen}”`);
  closeMenu();
});
function closeMenu() { demo.menuOpen = false; menu.classList.remove("open"); menu.setAttribute("aria-hidden", "true"); }
tl.addEventListener("grasp", () => { if (demo.menuOpen) closeMenu(); demo.selected.clear(); layout(); detail("Grasp: closed"); });

// Cursors, one per user, and select under the cursor.
const cursors = new Map();
function cursorEl(user) {
  let el = cursors.get(user);
  if (!el) {
    el = document.createElement("div");
    el.className = "cursor";
    el.style.borderColor = color(user);
    $("#cursors").appendChild(el);
    cursors.set(user, el);
  }
  return el;
}
function moveCursor(e) {
  if (!e.position) return;
  const [x, y] = toArea(e.position), a = area();
  const el = cursorEl(e.user);
  el.style.display = "block";
  el.style.left = `${x - a.left}px`;
  el.style.top = `${y - a.top}px`;
  for (const it of track.children) it.classList.remove("hover");
  itemAt(x, y)?.classList.add("hover");
}
tl.addEventListener("cursorstart", (ev) => moveCursor(ev.detail));
tl.addEventListener("cursormove", (ev) => moveCursor(ev.detail));
tl.addEventListener("cursorend", (ev) => { const el = cursors.get(ev.detail.user); if (el) el.style.display = "none"; });
tl.addEventListener("select", (ev) => {
  const [x, y] = toArea(ev.detail.position ?? [0.5, 0.5]);
  const el = itemAt(x, y);
  if (el) {
    const id = Number(el.dataset.id);
    demo.selected.has(id) ? demo.selected.delete(id) : demo.selected.add(id);
    layout();
    detail(demo.items[id]?.text ?? "");
  }
});

// ---------- live view
const canvas = $("#view"), ctx = canvas.getContext("2d");
let preview = null, sourceSize = [320, 240], intr = null;
const trails = new Map();
let hands = [];
tl.addEventListener("hello", (ev) => { const s = ev.detail.sources?.[0]; if (s) { sourceSize = [s.width, s.height]; intr = s; } });
// Joints (MediaPipe order, mm in the camera frame) → pixels through the source's intrinsics.
function drawJoints(ctx, joints, sx, sy, c) {
  const px = joints.map((p) => projectJoint(p, intr));
  ctx.strokeStyle = c; ctx.lineWidth = 3;
  for (const [a, b] of HAND_BONES) {
    if (!px[a] || !px[b]) continue;
    ctx.beginPath(); ctx.moveTo(px[a][0] * sx, px[a][1] * sy); ctx.lineTo(px[b][0] * sx, px[b][1] * sy); ctx.stroke();
  }
  ctx.fillStyle = "#fff";
  for (const p of px) if (p) { ctx.beginPath(); ctx.arc(p[0] * sx, p[1] * sy, 3.5, 0, 7); ctx.fill(); }
}
tl.addEventListener("preview", (ev) => {
  const m = ev.detail;
  const img = new ImageData(m.width, m.height);
  for (let i = 0; i < m.depth.length; i++) {
    const v = m.depth[i];
    img.data[4 * i] = v * 0.55; img.data[4 * i + 1] = v * 0.7; img.data[4 * i + 2] = v; img.data[4 * i + 3] = 255;
  }
  createImageBitmap(img).then((b) => { preview = b; });
});
let fpsCount = 0;
const lat = [];
tl.addEventListener("hands", (ev) => {
  hands = ev.detail.hands;
  // Frame left the engine → drawn here (same clock when the browser runs on the server's machine).
  if (ev.detail.wall_ms) { lat.push(Date.now() - ev.detail.wall_ms); if (lat.length > 30) lat.shift(); }
  demo.frames++;
  fpsCount++;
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
  $("#fps").textContent = fpsCount;
  fpsCount = 0;
  if (lat.length) { const s = [...lat].sort((a, b) => a - b); $("#latency").textContent = s[s.length >> 1].toFixed(0); demo.latencyMs = s[s.length >> 1]; }
}, 1000);
setInterval(async () => {
  try {
    const s = await (await fetch("/api/status")).json();
    $("#engine").textContent = (s.sources?.[0]?.engine_ms ?? 0).toFixed(2);
  } catch { /* server restarting */ }
}, 2000);
function draw() {
  const [w, h] = [canvas.width, canvas.height];
  ctx.fillStyle = "#000";
  ctx.fillRect(0, 0, w, h);
  ctx.save();
  // Mirror, so that the view is what the user sees in a mirror.
  ctx.translate(w, 0);
  ctx.scale(-1, 1);
  if (preview) { ctx.imageSmoothingEnabled = true; ctx.drawImage(preview, 0, 0, w, h); }
  const sx = w / sourceSize[0], sy = h / sourceSize[1];
  for (const hand of hands) {
    const c = color(hand.user);
    for (const t of hand.tips) {
      const tr = trails.get(t.id);
      if (tr && tr.length > 1) {
        ctx.strokeStyle = c; ctx.globalAlpha = 0.5; ctx.lineWidth = 3; ctx.beginPath();
        tr.forEach((p, i) => (i ? ctx.lineTo(p[0] * sx, p[1] * sy) : ctx.moveTo(p[0] * sx, p[1] * sy)));
        ctx.stroke(); ctx.globalAlpha = 1;
      }
      ctx.strokeStyle = c; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(hand.palm_px[0] * sx, hand.palm_px[1] * sy); ctx.lineTo(t.px[0] * sx, t.px[1] * sy); ctx.stroke();
      ctx.fillStyle = "#fff"; ctx.beginPath(); ctx.arc(t.px[0] * sx, t.px[1] * sy, 6, 0, 7); ctx.fill();
    }
    if (Array.isArray(hand.joints) && hand.joints.length === 21) drawJoints(ctx, hand.joints, sx, sy, c);
    ctx.fillStyle = c; ctx.beginPath(); ctx.arc(hand.palm_px[0] * sx, hand.palm_px[1] * sy, 12, 0, 7); ctx.fill();
  }
  ctx.restore();
  requestAnimationFrame(draw);
}
requestAnimationFrame(draw);
loadItems();
