# Push model parameters fitted to the reference world. Produced by:
#   foresight calibrate --singles 40 --scenes 30 --seed 1000 --rounds 2
# Fit log (robust loss per block, before -> after):
#   global single-object: loss 6.53924 -> 6.51814 (18 evaluations)
#   cube: loss 4.28668 -> 4.23362 (18 evaluations)
#   rect: loss 5.79804 -> 5.73929 (15 evaluations)
#   half-cube: loss 7.37848 -> 7.17396 (8 evaluations)
#   cylinder: loss 2.6016 -> 2.6016 (8 evaluations)
#   half-cylinder: loss 5.82303 -> 5.55014 (72 evaluations)
#   triangle: loss 8.5985 -> 6.53501 (77 evaluations)
#   concave: loss 11.1406 -> 7.81312 (149 evaluations)
#   object-object friction: loss 23.4149 -> 23.2796 (21 evaluations)
#   global single-object: loss 5.66382 -> 4.51085 (48 evaluations)
#   cube: loss 3.35835 -> 3.15684 (14 evaluations)
#   rect: loss 3.80323 -> 3.55105 (18 evaluations)
#   half-cube: loss 5.48354 -> 4.92254 (20 evaluations)
#   cylinder: loss 2.60575 -> 2.6027 (12 evaluations)
#   half-cylinder: loss 5.17245 -> 5.00349 (60 evaluations)
#   triangle: loss 4.66544 -> 4.46268 (51 evaluations)
#   concave: loss 6.48718 -> 4.90004 (65 evaluations)
#   object-object friction: loss 15.1077 -> 14.9614 (15 evaluations)
shapes:
  cube:
    torsion_radius_m: 0.0302261
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  rect:
    torsion_radius_m: 0.0427178
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  half-cube:
    torsion_radius_m: 0.0223433
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  cylinder:
    torsion_radius_m: 0.0288627
    cop_offset_x_m: 0
    cop_offset_y_m: 0
    friction_weight: 1
  half-cylinder:
    torsion_radius_m: 0.0226774
    cop_offset_x_m: -0.000733366
    cop_offset_y_m: -0.00274898
    friction_weight: 1
  triangle:
    torsion_radius_m: 0.0313117
    cop_offset_x_m: -0.0056312
    cop_offset_y_m: 0.00187213
    friction_weight: 1
  concave:
    torsion_radius_m: 0.0261899
    cop_offset_x_m: -0.000583892
    cop_offset_y_m: 0.00216573
    friction_weight: 1
unknown_torsion_factor: 1.6
pusher_object_friction: 0.0899849
object_object_friction: 0.264063
post_push_slide_m: 0
pusher_inflation_m: 0
