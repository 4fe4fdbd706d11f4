version: 1
units: m
frame: table
strokes:
  - points: [[0.02, 0.02], [0.05, 0.02], [0.05, 0.05]]
  - points: [[0.06, 0.06], [0.07, 0.07]]
