# Reach Bravo 7 (example-robot-data): its URDF gives no velocity for the continuous joints
# joint1, joint4 and joint6; 0.5 rad/s each, a conservative guess for the benchmark (not a datasheet value).
joints:
  joint1: {velocity: 0.5}
  joint4: {velocity: 0.5}
  joint6: {velocity: 0.5}
