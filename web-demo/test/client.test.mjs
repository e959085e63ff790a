// Node's own test runner: node --test web-demo/test/
import { test } from "node:test";
import assert from "node:assert/strict";
import { HAND_BONES, PointerMapper, backoff, gestureNames, parseMessage, projectJoint, toViewport } from "../touchless-core.js";

test("gesture names follow Hammer.js beside touchless's own", () => {
  assert.deepEqual(gestureNames({ kind: "swipe", phase: "instant", direction: "left" }), ["swipe", "swipeleft"]);
  assert.ok(gestureNames({ kind: "zoom", phase: "begin", direction: "in" }).includes("pinchout"));
  assert.ok(gestureNames({ kind: "zoom", phase: "update", direction: "out" }).includes("pinchin"));
  assert.ok(gestureNames({ kind: "zoom", phase: "end", direction: "out" }).includes("zoomend"));
  assert.ok(!gestureNames({ kind: "zoom", phase: "end", direction: "out" }).includes("pinchin"));
  assert.deepEqual(gestureNames({ kind: "push", phase: "instant", shape: "open" }), ["push", "pushopen"]);
  assert.deepEqual(gestureNames({ kind: "rotate", phase: "begin" }), ["rotatestart"]);
  assert.deepEqual(gestureNames({ kind: "select", phase: "instant" }), ["select", "tap"]);
});

test("pointer events: target fixed at down, one pointer per touch, up and cancel", () => {
  const log = [];
  const a = { name: "a" }, b = { name: "b" };
  const m = new PointerMapper({
    hitTest: (x) => (x < 50 ? a : b),
    dispatch: (t, type, init) => log.push([t.name, type, init.pointerId, init.pointerType, init.isPrimary]),
    viewport: () => [100, 100],
  });
  m.update([{ id: 7, phase: "down", x: 0.2, y: 0.5 }]);
  m.update([{ id: 7, phase: "move", x: 0.8, y: 0.5 }, { id: 9, phase: "down", x: 0.9, y: 0.1 }]);
  m.update([{ id: 7, phase: "up", x: 0.8, y: 0.5 }]);
  const downs = log.filter((l) => l[1] === "pointerdown");
  assert.equal(downs.length, 2);
  assert.notEqual(downs[0][2], downs[1][2], "each touch its own pointerId");
  assert.equal(downs[0][3], "touch");
  assert.equal(downs[0][4], true, "the first pointer is primary");
  assert.equal(downs[1][4], false);
  // Touch 7 moved over b, but its move and up still go to a.
  assert.deepEqual(log.filter((l) => l[2] === downs[0][2] && (l[1] === "pointermove" || l[1] === "pointerup")).map((l) => l[0]), ["a", "a"]);
  m.cancelAll();
  assert.ok(log.some((l) => l[1] === "pointercancel" && l[2] === downs[1][2]));
  assert.equal(m.live.size, 0);
});

test("viewport mapping clamps and backoff grows to a bound", () => {
  assert.deepEqual(toViewport(0.5, 2, 200, 100), [100, 100]);
  assert.equal(backoff(0), 250);
  assert.equal(backoff(10), 5000);
});

test("bad messages are ignored", () => {
  assert.equal(parseMessage("{nope"), null);
  assert.equal(parseMessage("[1,2]"), null);
  assert.equal(parseMessage('{"type":"hands","hands":[]}').type, "hands");
});

test("joints project through the intrinsics and the bones cover all 21", () => {
  const k = { fx: 200, fy: 200, cx: 160, cy: 120 };
  assert.deepEqual(projectJoint([100, -50, 500], k), [200, 100]);
  assert.equal(projectJoint([0, 0, 0], k), null);
  assert.equal(projectJoint([0, 0, 500], null), null);
  const seen = new Set(HAND_BONES.flat());
  assert.equal(seen.size, 21);
  assert.equal(HAND_BONES.length, 21);
});
