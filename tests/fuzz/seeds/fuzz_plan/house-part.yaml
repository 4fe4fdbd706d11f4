# sketchbot stroke plan (docs/plan-format.md): a house, drawn by hand for the bundled demo.
# 120 x 80 mm region of config/loopback.yaml; table frame, metres.
version: 1
units: m
frame: table
region_m: {x: [0.0, 0.12], y: [0.0, 0.08]}
strokes:
  - closed: true
    points: [[0.0200, 0.0100], [0.0700, 0.0100], [0.0700, 0.0450], [0.0200, 0.0450], [0.0200, 0.0100]]
  - points: [[0.0150, 0.0450], [0.0450, 0.0680], [0.0750, 0.0450]]
  - points: [[0.0570, 0.0560], [0.0570, 0.0660], [0.0630, 0.0660], [0.0630, 0.0515]]
  - points: [[0.0400, 0.0100], [0.0400, 0.0300], [0.0500, 0.0300], [0.0500, 0.0100]]
