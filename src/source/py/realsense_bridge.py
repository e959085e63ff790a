# touchless's RealSense bridge: librealsense (PyPI's pyrealsense2) → touchless over a pipe.
# Run by `touchless serve --source realsense[:FILE.bag]` as `python3 -c <this> [FILE.bag]`.
# stdout: one JSON line (width, height, fx, fy, cx, cy, depth_scale_mm, fps, device), then per
# frame a little-endian f64 timestamp (ms) and width*height little-endian u16 depth units.
# Errors go to stderr, one line, and the exit code is nonzero: 2 no pyrealsense2, 3 no camera.
import json, struct, sys

try:
    import pyrealsense2 as rs
except ImportError:
    sys.stderr.write("pyrealsense2 is not installed (pip install pyrealsense2)\n")
    sys.exit(2)

path = sys.argv[1] if len(sys.argv) > 1 else None
pipe = rs.pipeline()
cfg = rs.config()
if path:
    cfg.enable_device_from_file(path, repeat_playback=False)
else:
    if len(rs.context().query_devices()) == 0:
        sys.stderr.write("no RealSense camera connected\n")
        sys.exit(3)
    cfg.enable_stream(rs.stream.depth)
try:
    profile = pipe.start(cfg)
except RuntimeError as e:
    sys.stderr.write("librealsense could not start: %s\n" % e)
    sys.exit(3)
dev = profile.get_device()
if path:
    dev.as_playback().set_real_time(False)
stream = profile.get_stream(rs.stream.depth).as_video_stream_profile()
intr = stream.get_intrinsics()
scale = dev.first_depth_sensor().get_depth_scale() * 1000.0
name = dev.get_info(rs.camera_info.name) if dev.supports(rs.camera_info.name) else "RealSense"
out = sys.stdout.buffer
out.write((json.dumps({"width": intr.width, "height": intr.height, "fx": intr.fx, "fy": intr.fy, "cx": intr.ppx, "cy": intr.ppy,
                       "depth_scale_mm": scale, "fps": stream.fps(), "device": name}) + "\n").encode())
out.flush()
try:
    while True:
        ok, frames = pipe.try_wait_for_frames(2000)
        if not ok:
            break
        d = frames.get_depth_frame()
        if not d:
            continue
        out.write(struct.pack("<d", d.get_timestamp()))
        out.write(bytes(d.get_data()))
        out.flush()
except BrokenPipeError:
    pass
finally:
    pipe.stop()
