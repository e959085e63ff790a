// LeapJS, the Leap Motion JavaScript client, against a real `touchless serve` on the swipe
// script: its last release (npm `leapjs` 1.1.1) negotiates protocol version 6 and builds its
// own Frame, Hand, Finger and Bone objects from touchless's frames; the last release with
// gestures (0.6.4, installed as `leapjs-0.6`; 1.x dropped them) enables gestures and
// receives swipes as its Gesture objects.
//   node --test web-demo/test/leap.test.mjs   (after `cargo build`)
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { existsSync } from "node:fs";
import { fileURLToPath } from "node:url";
import Leap from "leapjs";
import Leap06 from "leapjs-0.6";

const ROOT = fileURLToPath(new URL("../../", import.meta.url));
const BIN = process.env.TOUCHLESS_BIN ?? `${ROOT}target/debug/touchless`;

function serve() {
  return new Promise((resolve, reject) => {
    const p = spawn(BIN, ["serve", "--source", "synth:swipe", "--http", "127.0.0.1:0", "--leap", "127.0.0.1:0", "--no-tuio"], { cwd: ROOT, stdio: ["ignore", "ignore", "pipe"] });
    let err = "";
    const timer = setTimeout(() => reject(new Error(`serve did not start: ${err}`)), 30000);
    p.stderr.on("data", (d) => {
      err += d;
      const m = /LeapJS apps connect to ws:\/\/([\d.]+):(\d+)\/v6\.json/.exec(err);
      if (m) { clearTimeout(timer); resolve({ p, host: m[1], port: Number(m[2]) }); }
    });
    p.on("exit", (c) => reject(new Error(`serve exited ${c}: ${err}`)));
  });
}

test("LeapJS reads touchless's frames and gestures", { timeout: 90000 }, async () => {
  assert.ok(existsSync(BIN), `${BIN} not found: run cargo build first`);
  const { p, host, port } = await serve();
  try {
    const controller = new Leap.Controller({ host, port, frameEventName: "deviceFrame" });
    const seen = { frames: 0, hands: 0, fingers: 0, version: null };
    await new Promise((resolve, reject) => {
      const timer = setTimeout(() => reject(new Error(`not enough in 40 s: ${JSON.stringify(seen)}`)), 40000);
      controller.on("ready", () => { seen.version = controller.connection.protocol.version; });
      controller.on("deviceFrame", (frame) => {
        seen.frames += 1;
        assert.ok(frame.valid && frame.id >= 0 && frame.timestamp >= 0 && frame.currentFrameRate > 0, "a valid frame");
        for (const hand of frame.hands) {
          seen.hands += 1;
          assert.ok(["left", "right"].includes(hand.type), hand.type);
          assert.equal(hand.palmPosition.length, 3);
          // Millimetres, y up: the swipe script's hand is above the device.
          assert.ok(hand.palmPosition[1] > 0 && hand.palmPosition[1] < 600, `palm y ${hand.palmPosition[1]}`);
          const n = frame.interactionBox.normalizePoint(hand.palmPosition, true);
          assert.ok(n.every((v) => v >= 0 && v <= 1), `normalised ${n}`);
          for (const f of hand.fingers) {
            seen.fingers += 1;
            assert.equal(f.handId, hand.id);
            assert.ok(f.type >= 0 && f.type <= 4, `type ${f.type}`);
            assert.equal(f.tipPosition.length, 3);
            assert.equal(f.bones.length, 4);
            // Bones run from the palm to the tip, and each is as long as its joints are apart.
            assert.ok(f.bones.every((b) => b.length > 0 && Number.isFinite(b.length)), "bone lengths");
            assert.ok(f.distal.nextJoint.every((v, i) => Math.abs(v - f.tipPosition[i]) < 1e-3), "the distal bone ends at the tip");
          }
        }
        if (seen.hands >= 30 && seen.fingers > 0) { clearTimeout(timer); resolve(); }
      });
      controller.connect();
    });
    controller.disconnect();
    assert.equal(seen.version, 6, "LeapJS negotiated protocol version 6");
    // Gestures, with the last LeapJS that had them.
    const old = new Leap06.Controller({ host, port, enableGestures: true, frameEventName: "deviceFrame" });
    const swipe = await new Promise((resolve, reject) => {
      const timer = setTimeout(() => reject(new Error("no swipe gesture in 40 s")), 40000);
      old.on("deviceFrame", (frame) => {
        const g = frame.gestures.find((g) => g.type === "swipe");
        if (g) { clearTimeout(timer); resolve(g); }
      });
      old.connect();
    });
    old.disconnect();
    assert.equal(swipe.direction.length, 3);
    assert.ok(Math.abs(swipe.direction[0]) === 1 || Math.abs(swipe.direction[1]) === 1, `direction ${swipe.direction}`);
    assert.ok(["start", "update", "stop"].includes(swipe.state), swipe.state);
    assert.equal(swipe.handIds.length, 1, "the swipe names its hand");
  } finally {
    p.kill();
  }
});
