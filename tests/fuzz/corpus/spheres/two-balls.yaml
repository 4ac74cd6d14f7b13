%YAML:1.0
---
observations:
   -
      camera: left
      stem: s000
      points: !!opencv-matrix
         rows: 5
         cols: 2
         dt: d
         data: [ 100., 200., 110., 205., 120., 200., 115., 190., 105., 190. ]
   -
      camera: ir
      stem: "7"
      points: !!opencv-matrix
         rows: 6
         cols: 2
         dt: d
         data: [ 10., 20., 11., 25., 12., 20., 11.5, 19., 10.5, 19., 10., 19.5 ]
