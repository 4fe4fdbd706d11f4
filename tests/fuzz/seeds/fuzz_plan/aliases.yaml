version: 1
units: mm
frame: table
strokes:
  - &sq
    closed: true
    points: &pts [[20, 20], [50, 20], [50, 50], [20, 50], [20, 20]]
  - points: *pts
