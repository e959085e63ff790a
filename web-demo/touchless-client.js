// touchless-client.js: connect a web page to `touchless serve`.
//
//   <script type="module">
//     import { TouchlessClient } from "/touchless-client.js";
//     const tl = new TouchlessClient({ pointerEvents: true });   // ws://<this host>/ws
//     tl.addEventListener("swipeleft", (e) => console.log("swipe", e.detail));
//     tl.addEventListener("hands", (e) => draw(e.detail.hands));
//   </script>
//
// Events (CustomEvent, payload in `detail`): `hello`, `hands`, `touches`, `preview`,
// `gesture` (every gesture event), and per gesture its touchless and Hammer.js-style names:
// swipe, swipeleft/right/up/down, zoomstart/zoommove/zoomend with pinchstart/pinchmove/pinchend
// and pinchin/pinchout, rotatestart/rotatemove/rotateend, windowstart/windowmove/windowend,
// cursorstart/cursormove/cursorend, push, pushopen, pushpoint, select (also `tap`), grasp,
// letterstart/letterend; `open`, `close` for the connection. It reconnects by itself.
// With `pointerEvents: true` every fingertip is also a DOM PointerEvent (pointerType "touch").

import { PointerMapper, backoff, gestureNames, parseMessage } from "./touchless-core.js";

export class TouchlessClient extends EventTarget {
  constructor({ url, pointerEvents = false, channels, token } = {}) {
    super();
    const loc = globalThis.location;
    const base = url ?? `${loc?.protocol === "https:" ? "wss" : "ws"}://${loc?.host ?? "127.0.0.1:6450"}/ws`;
    this.url = token ? `${base}${base.includes("?") ? "&" : "?"}token=${encodeURIComponent(token)}` : base;
    this.channels = channels;
    this.attempt = 0;
    this.closed = false;
    this.connected = false;
    this.latencyMs = null;
    this.hello = null;
    if (pointerEvents && globalThis.document) {
      this.pointers = new PointerMapper({
        hitTest: (x, y) => document.elementFromPoint(x, y),
        dispatch: (target, type, init) => target.dispatchEvent(new PointerEvent(type, init)),
        viewport: () => [window.innerWidth, window.innerHeight],
      });
    }
    this.connect();
  }

  emit(name, detail) {
    this.dispatchEvent(new CustomEvent(name, { detail }));
  }

  connect() {
    if (this.closed) return;
    const ws = new WebSocket(this.url);
    this.ws = ws;
    ws.onopen = () => {
      this.attempt = 0;
      this.connected = true;
      if (this.channels) ws.send(JSON.stringify({ type: "subscribe", channels: this.channels }));
      this.emit("open", {});
    };
    ws.onmessage = (ev) => this.handle(ev.data);
    ws.onclose = () => {
      const was = this.connected;
      this.connected = false;
      this.pointers?.cancelAll();
      if (was) this.emit("close", {});
      if (!this.closed) setTimeout(() => this.connect(), backoff(this.attempt++));
    };
    ws.onerror = () => {};
  }

  handle(text) {
    const m = parseMessage(text);
    if (!m) return;
    switch (m.type) {
      case "hello":
        this.hello = m;
        this.emit("hello", m);
        break;
      case "hands":
        this.emit("hands", m);
        break;
      case "touches":
        this.pointers?.update(m.touches);
        this.emit("touches", m);
        break;
      case "preview":
        this.emit("preview", m);
        break;
      case "gestures":
        for (const e of m.events) {
          e.t_ms = m.t_ms;
          e.source = m.source;
          this.emit("gesture", e);
          for (const n of gestureNames(e)) this.emit(n, e);
        }
        break;
      default:
        this.emit(m.type, m);
    }
  }

  subscribe(channels, filters = {}) {
    this.channels = channels;
    if (this.connected) this.ws.send(JSON.stringify({ type: "subscribe", channels, ...filters }));
  }

  close() {
    this.closed = true;
    this.ws?.close();
  }
}
