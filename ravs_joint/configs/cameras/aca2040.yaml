# Basler acA2040-35gc (Sony IMX265, global shutter), 2048x1536 at 30 fps as in the paper (FACTS.md).
# Lens: the paper does not name it. We choose a 12 mm C-mount lens: pixel 3.45 um gives
# fx = fy = 12 mm / 3.45 um = 3478.3 px; horizontal field of view 2*atan(1024/3478) = 32.8 deg,
# so at the 0.40 m working distance of the tasks the view is 0.235 m x 0.177 m, enough for the
# 70 mm large initial error. Principal point at the centre of the 2048x1536 ROI; no distortion.
name: aca2040
width: 2048
height: 1536
fx: 3478.26
fy: 3478.26
cx: 1024.0
cy: 768.0
fps: 30.0
lens: 12 mm
shutter: global
exposure: 0.004        # s (motion blur in the renderer)
