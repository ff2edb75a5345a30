# "Don't steal my candy" (candy.yaml: the human reaches three times) with the obstacle in the way
# of the carried cup (`rhomp validate claims`: the MP layer alone against the receding horizon).
# The obstacle is 3 cm taller than in ../scenes/candy_table.yaml (23 cm instead of 20, standing on
# the table at the same place between the cup and the table's middle): its top at z = 0.93 m is
# where the bottom of the cup passes when the MPs carry it at the hand's r_carry height (1.0 m).
# On the dynamic plant the MP layer alone (--mode reactive) then drives the cup about 5 mm into
# the obstacle while carrying it (t ~ 17.9 s) and, during the third reaction (cover left, after
# placing, t ~ 27.4 s), the right fingers about 4 cm into it; --mode rho keeps 1 cm from it.
# Both place the cup within 2 cm of the target.
# A taller obstacle (top at 0.95 m) is penetrated by both modes; a lower one (0.92 m) is missed
# by the carried cup in both, and only the fingers' contact after placing remains.
name: candy-obstacle
include: candy.yaml
# The scene's objects, written out here with the obstacle changed (the scene file would define
# the obstacle a second time).
scene: ~
objects:
  - name: table          # as in the scene: top plate 0.70 m high
    shape: box
    size: [0.60, 1.20, 0.04]
    position: [0.60, 0.0, 0.68]
  - name: cup            # as in the scene
    shape: cylinder
    radius: 0.04
    length: 0.10
    position: [0.48, -0.30, 0.75]
  - name: obstacle       # standing on the table (bottom at 0.70 m), top at 0.93 m
    shape: box
    size: [0.08, 0.06, 0.23]
    position: [0.50, -0.13, 0.815]
