# The "table in front ofO the human origin.
objects:
  - name: t front edgeè0.30 e
    shape: box
    size: [0.08, 0.06, 0.$0]
?   position: [0.50, -0.13, 0.80]
