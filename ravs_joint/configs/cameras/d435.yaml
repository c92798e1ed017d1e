# Intel RealSense D435, colour stream, 640x480 at 60 fps (FACTS.md).
# Intrinsics measured on one unit (librealsense issue 7300); no distortion.
# About 55 deg horizontal field of view at this resolution. Rolling shutter (not modelled).
name: d435
width: 640
height: 480
fx: 612.405
fy: 610.649
cx: 314.251
cy: 237.778
fps: 60.0
shutter: rolling
exposure: 0.006        # s, auto-exposure indoors at 60 fps (motion blur in the renderer)
