# Limits for the made-up 12-DoF test arm testarm12 (arm12.urdf): rad/s^2, rad/s^3; velocities are
# the URDF's. Acceleration 4x and jerk 40x the velocity limit, lighter joints faster.
joints:
  b1: {acceleration: 6.4, jerk: 64}
  b2: {acceleration: 6.4, jerk: 64}
  b3: {acceleration: 7.2, jerk: 72}
  b4: {acceleration: 7.2, jerk: 72}
  b5: {acceleration: 8, jerk: 80}
  b6: {acceleration: 8, jerk: 80}
  b7: {acceleration: 8.8, jerk: 88}
  b8: {acceleration: 8.8, jerk: 88}
  b9: {acceleration: 10.4, jerk: 104}
  b10: {acceleration: 10.4, jerk: 104}
  b11: {acceleration: 12, jerk: 120}
  b12: {acceleration: 12, jerk: 120}
