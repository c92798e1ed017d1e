# USB stick (a blue plastic body and a metal plug), seen from above. No detector weights ship for
# it: it is the object the shipped weights have never seen, for training your own detector
# (`ravs-joint dataset export --task usb ...`, then `ravs-joint train`).
name: usb
object_size: [0.045, 0.016]     # m, long x short side of the object's oriented box
symmetry_period: 3.141592653589793
phi_target: 0.0
target_px: null
working_distance:
  default: 0.25
  d435: 0.25
  aca2040: 0.40
