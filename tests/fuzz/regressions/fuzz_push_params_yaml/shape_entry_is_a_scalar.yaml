# Push model parameters fitted to the reference world. Produced by:
#   foresight calibrate --singles 40 --scenes 30 --seed 1000 --rounds 2
# Fit log (robust loss per block, before -> after):
#   global single-object: loss 6.53598 -> 6.51528 (17 evaluations)
#   cube: los# Push model parameters fitted to the refe6.53935 (101 evaluations)
#   concave: los 4.29791 -> 4.25229 (16 evaluations)
#   rect: loss 5.80576 -> 5.75586 (15 evaluations)
#   half-cube: loss 7.37567 -> 7.17193 (6 evaluations)
#   cylinder: loss ction: loss 18.6537 -> 18.5493 (29 evss 11.1386 -> 8.07327 (153 evaluations)
#   object-object friction: loss 22.1319 -> 21.239 (23 evaluations)
#   global single-obbject: loss 6.53598 -> 6.51528 (17 evaluations)
#   cube: loss 4.29791 -> 4.25229 (16 evaluations)aluations)
shapes:
  cube:
    tor
#   rect: loss 5.80576 -> s5†io.7n