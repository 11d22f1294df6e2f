# Push model parameters fitted to the reference world. Produced by:
#   foresight calibrate --singles 40 --scenes 30 --seed 1000 --rounds 2
# Fit log (robust loss per block, before -> after):
#   global single-object: loss 6.53598 -> 6.51528 (17 evaluations)
#   cube: loss 4.29791 -> 4.25229 (16 evaluations)
#   rect: loss 5.80576 -> 5.75586 (15 evaluations)
#   half-cube: loss 7.37567 -> 7.17193 (6 evaluations)
#   cylinder: loss 2.60153 -> 2.60153 (8 evaluations)
#   half-cylinder: loss 5.78887 -> 5.59688 (59 evaluations)
#   triangle: loss 8.59864 -> 6.53935 (101 evaluations)
#   concave: loss 11.1386 -> 8.07327 (153 evaluations)
#   object-object friction: loss 22.1319 -> 21.239 (23 evaluations)
#   global single-object: loss 5.71302 -> 4.81625 (35 evaluations)
#   cube: loss 3.104 -> 2.85804 (18 evaluations)
#   rect: loss 3.76097 -> 3.4549 (26 evaluations)
#   half-cube: loss 5.08355 -> 4.60523 (18 evaluations)
#   cylinder: loss 2.60559 -> 2.53209 (10 evaluations)
#   half-cylinder: loss 5.17271 -> 4.97733 (52 evaluations)
#   triangle: loss 4.77153 -> 4.46102 (89 evaluations)
#   concave: loss 9.2154 -> 4.54814 (98 evaluations)
#   object-object friction: loss 18.6537 -> 18.5493 (29 evaluations)
shapes:
  cube:
    torsion_radius_m: 0.0298042
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  rect:
    torsion_radius_m: 0.0407959
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  half-cube:
    torsion_radius_m: 0.023937
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  cylinder:
    torsion_radius_m: 0.0236127
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  half-cylinder:
    torsion_radius_m: 0.0239982
    cop_offset_x_m: 0.000813042
    cop_offset_y_m: -0.00280045
    friction_weight: 1
  triangle:
    torsion_radius_m: 0.0323115
    cop_offset_x_m: -0.00719402
    cop_offset_y_m: 0.00163638
    friction_weight: 1
  concave:
    torsion_radius_m: 0.0254464
    cop_offset_x_m: 0.000239951
    cop_offset_y_m: 0.00183669
    friction_weight: 1
unknown_torsion_factor: 1.6
pusher_object_friction: 0.05
object_object_friction: 0.204883
post_push_slide_m: 0
pusher_inflation_m: 0
