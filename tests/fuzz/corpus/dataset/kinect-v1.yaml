%YAML:1.0
---
board:
   type: chessboard
   cols: 8
   rows: 6
   square_mm: 50.
cameras:
   ir:
      model: pinhole
      width: 640
      height: 480
   left:
      model: pinhole
      width: 640
      height: 480
depth:
   unit_mm: 1.
   encoding: kinect_disparity
   invalid: 2047
