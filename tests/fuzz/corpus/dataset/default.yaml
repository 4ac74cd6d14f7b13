%YAML:1.0
---
board:
   type: chessboard
   cols: 9
   rows: 6
   square_mm: 40.
cameras:
   ir:
      model: pinhole
      width: 640
      height: 480
   left:
      model: fisheye
      width: 1280
      height: 800
   right:
      model: fisheye
      width: 1280
      height: 800
depth:
   unit_mm: 1.
