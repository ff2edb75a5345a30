# The "don't steal my candy" scene (paper sec. V, Fig. 5): a table in front of the humanoid, the
# cup with the candy on its right side, and the obstacle between the cup and the table centre.
# World frame: z up, x away from the robot's front, y to its left; the robot base is at the origin.
objects:
  - name: table          # top plate, 0.70 m high, front edge 0.30 m in front of the robot
    shape: box
    size: [0.60, 1.20, 0.04]
    position: [0.60, 0.0, 0.68]
  - name: cup            # 8 cm diameter, 10 cm high, standing on the table
    shape: cylinder
    radius: 0.04
    length: 0.10
    position: [0.48, -0.30, 0.75]
  - name: obstacle       # the yellow block of Fig. 5, in the way from the cup to the centre
    shape: box
    size: [0.08, 0.06, 0.20]
    position: [0.50, -0.13, 0.80]
