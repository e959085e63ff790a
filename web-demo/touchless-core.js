// touchless-core.js: the browser client's logic without the browser. It turns touchless-ws/1
// messages into named events and fingertip touches into Pointer Events calls. No DOM here,
// so Node's own test runner covers it (test/client.test.mjs).

/** Hammer.js-style names for a touchless gesture event, beside touchless's own. */
export function gestureNames(e) {
  const names = [];
  const phase = e.phase;
  const suffix = { begin: "start", update: "move", end: "end", instant: "" }[phase] ?? "";
  switch (e.kind) {
    case "swipe":
      names.push("swipe", "swipe" + e.direction);
      break;
    case "zoom":
      // Hammer: pinchout = fingers apart (zoom in), pinchin = together (zoom out).
      names.push("zoom" + suffix, "pinch" + suffix);
      if (phase === "begin" || phase === "update") names.push(e.direction === "in" ? "pinchout" : "pinchin");
      break;
    case "rotate":
      names.push("rotate" + suffix);
      break;
    case "window":
      names.push("window" + suffix);
      break;
    case "cursor":
      names.push("cursor" + suffix);
      break;
    case "push":
      names.push("push", "push" + (e.shape ?? ""));
      break;
    case "select":
      names.push("select", "tap");
      break;
    case "grasp":
      names.push("grasp");
      break;
    case "letter":
      names.push("letter" + suffix);
      break;
    default:
      names.push(String(e.kind));
  }
  return [...new Set(names.filter(Boolean))];
}

/** Normalised screen coordinates (0..1) to viewport pixels. */
export function toViewport(x, y, width, height) {
  return [Math.min(Math.max(x, 0), 1) * width, Math.min(Math.max(y, 0), 1) * height];
}

/**
 * Fingertip touches → Pointer Events, one pointer per fingertip track. The target is fixed at
 * pointerdown (the Pointer Events rule without capture: later events go to the element under
 * the pointer for over/out, but move/up of a touch go to where it went down, as touch input does).
 * `hitTest(x, y)` returns the element at viewport pixels; `dispatch(target, type, init)` fires.
 */
export class PointerMapper {
  constructor({ hitTest, dispatch, viewport }) {
    this.hitTest = hitTest;
    this.dispatch = dispatch;
    this.viewport = viewport; // () => [width, height]
    this.live = new Map(); // touch id -> { pointerId, target, x, y }
    this.nextPointer = 100;
    this.primary = null;
  }

  init(t, p, state, extra = {}) {
    return {
      pointerId: state.pointerId,
      pointerType: "touch",
      isPrimary: state.pointerId === this.primary,
      clientX: p[0],
      clientY: p[1],
      screenX: p[0],
      screenY: p[1],
      pressure: extra.pressure ?? 0.5,
      width: 20,
      height: 20,
      bubbles: true,
      cancelable: true,
      composed: true,
      ...extra,
    };
  }

  /** Feed one `touches` message's list. */
  update(touches) {
    const [w, h] = this.viewport();
    for (const t of touches) {
      const p = toViewport(t.x, t.y, w, h);
      let s = this.live.get(t.id);
      if (t.phase === "down" || (!s && t.phase === "move")) {
        if (s) continue;
        const target = this.hitTest(p[0], p[1]);
        s = { pointerId: this.nextPointer++, target, x: p[0], y: p[1] };
        if (this.primary === null) this.primary = s.pointerId;
        this.live.set(t.id, s);
        if (target) {
          this.dispatch(target, "pointerover", this.init(t, p, s));
          this.dispatch(target, "pointerenter", this.init(t, p, s, { bubbles: false }));
          this.dispatch(target, "pointerdown", this.init(t, p, s, { buttons: 1, button: 0 }));
        }
      } else if (t.phase === "move" && s) {
        if (Math.abs(p[0] - s.x) < 0.01 && Math.abs(p[1] - s.y) < 0.01) continue;
        s.x = p[0];
        s.y = p[1];
        if (s.target) this.dispatch(s.target, "pointermove", this.init(t, p, s, { buttons: 1, button: -1 }));
      } else if (t.phase === "up" && s) {
        this.release(t.id, s, p, "pointerup");
      }
    }
  }

  release(id, s, p, type) {
    if (s.target) {
      this.dispatch(s.target, type, this.init({}, p, s, { buttons: 0, button: 0, pressure: 0 }));
      this.dispatch(s.target, "pointerout", this.init({}, p, s, { pressure: 0 }));
      this.dispatch(s.target, "pointerleave", this.init({}, p, s, { bubbles: false, pressure: 0 }));
    }
    this.live.delete(id);
    if (this.primary === s.pointerId) this.primary = null;
  }

  /** The connection dropped: every live pointer is cancelled. */
  cancelAll() {
    for (const [id, s] of [...this.live]) this.release(id, s, [s.x, s.y], "pointercancel");
  }
}

/** Reconnection delays: 250 ms doubling to 5 s. */
export function backoff(attempt) {
  return Math.min(5000, 250 * 2 ** Math.max(0, attempt));
}

/** Parse one server message; `null` for anything that is not a touchless-ws/1 object. */
export function parseMessage(text) {
  try {
    const m = JSON.parse(text);
    return m && typeof m === "object" && typeof m.type === "string" ? m : null;
  } catch {
    return null;
  }
}

/** The bones between the 21 joints (MediaPipe order: wrist, thumb 1-4, index 5-8, ...). */
export const HAND_BONES = [[0, 1], [1, 2], [2, 3], [3, 4], [0, 5], [5, 6], [6, 7], [7, 8], [5, 9], [9, 10], [10, 11], [11, 12],
  [9, 13], [13, 14], [14, 15], [15, 16], [13, 17], [0, 17], [17, 18], [18, 19], [19, 20]];

/** A joint (mm, camera frame) → image pixels through a source's intrinsics; null behind the camera. */
export function projectJoint(p, intr) {
  if (!intr || !Array.isArray(p) || !(p[2] > 0)) return null;
  return [intr.fx * p[0] / p[2] + intr.cx, intr.fy * p[1] / p[2] + intr.cy];
}
