# Write a RealSense .bag through librealsense's own recorder and software device, from raw
# depth frames: python3 scripts/realsense-write-bag.py RAW W H FX FY CX CY UNITS_M OUT.bag
# RAW holds the frames back to back, little-endian u16 in units of UNITS_M metres.
import sys
import numpy as np
import pyrealsense2 as rs

raw, W, H = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
fx, fy, cx, cy, units = map(float, sys.argv[4:9])
out = sys.argv[9]
frames = np.fromfile(raw, dtype="<u2").reshape(-1, H, W)
dev = rs.software_device()
sensor = dev.add_sensor("Depth")
intr = rs.intrinsics()
intr.width, intr.height, intr.ppx, intr.ppy, intr.fx, intr.fy = W, H, cx, cy, fx, fy
intr.model = rs.distortion.none
intr.coeffs = [0, 0, 0, 0, 0]
vs = rs.video_stream()
vs.type, vs.index, vs.uid, vs.width, vs.height, vs.fps, vs.bpp, vs.fmt = rs.stream.depth, 0, 0, W, H, 30, 2, rs.format.z16
vs.intrinsics = intr
profile = sensor.add_video_stream(vs)
sensor.add_read_only_option(rs.option.depth_units, units)
rec = rs.recorder(out, dev)
q = rs.frame_queue(len(frames) + 1)
sensor.open(profile)
sensor.start(q)
for i, img in enumerate(frames):
    f = rs.software_video_frame()
    f.pixels = np.ascontiguousarray(img)
    f.bpp, f.stride, f.timestamp, f.frame_number = 2, 2 * W, i * 1000.0 / 30.0, i
    f.domain = rs.timestamp_domain.hardware_clock
    f.profile = profile.as_video_stream_profile()
    sensor.on_video_frame(f)
    q.wait_for_frame()
sensor.stop()
sensor.close()
del rec
print(len(frames))
