%YAML:1.0
---
board:
   type: chessboard
   cols: 9
   rows: 6
   square_mm: 40.
cameras:
   left:
      model: pinhole
      width: 1024
      height: 768
   right:
      model: pinhole
      width: 1024
      height: 768
