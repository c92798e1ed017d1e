# Toy horse (a small plastic figure lying on its side), its oriented box seen from above.
name: horse
object_size: [0.080, 0.050]
symmetry_period: 3.141592653589793
phi_target: 0.0
target_px: null
working_distance:
  default: 0.30
  d435: 0.30
  aca2040: 0.55
