%YAML:1.0
---
left:
   model: fisheye
   image_width: 1280
   image_height: 800
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 4.8000322688758888e+02, 0., 6.4157591820647167e+02, 0.,
          4.8041223166089770e+02, 3.9752761738553897e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 4
      dt: d
      data: [ 3.2013825606922848e-02, -1.4958756752868270e-02,
          5.3557949533141599e-03, -9.3442680020900792e-04 ]
right:
   model: fisheye
   image_width: 1280
   image_height: 800
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 4.7884963128489784e+02, 0., 6.3717160711101189e+02, 0.,
          4.7918904195381543e+02, 4.0187538350247240e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 4
      dt: d
      data: [ 3.0897301953083146e-02, -1.5574996580012709e-02,
          7.2500950067094375e-03, -1.7876658173898148e-03 ]
ir:
   model: pinhole
   image_width: 640
   image_height: 480
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 5.7042395709512584e+02, 0., 3.1755548323652727e+02, 0.,
          5.7104714541490296e+02, 2.4144798332247166e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 5
      dt: d
      data: [ -5.6887629836574458e-02, 8.2011839281984536e-02,
          6.8895213639734389e-04, -7.9999389765712824e-04,
          -3.0362003856443182e-02 ]
T_left_right: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 9.9994281447980060e-01, -2.6446574074329393e-03,
       -1.0362121279568171e-02, 6.0352647827749024e+01,
       2.6001994600760585e-03, 9.9998736771453201e-01,
       -4.3015548501811633e-03, 2.9082419906945833e-01,
       1.0373366521192124e-02, 4.2743652813730130e-03,
       9.9993705955347933e-01, -6.0605962338727326e-01, 0., 0., 0., 1. ]
T_left_ir: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 9.9982851430279640e-01, -7.2412256697298345e-03,
       1.7044255274517091e-02, 2.9488323508661178e+01,
       6.9880013731634470e-03, 9.9986501885881862e-01,
       1.4869831850523844e-02, -3.3850029615778169e+01,
       -1.7149630429590133e-02, -1.4748176607778782e-02,
       9.9974415800387362e-01, -6.3036418972491139e+00, 0., 0., 0., 1. ]
depth:
   model: polynomial
   encoding: depth_mm
   unit_mm: 1.
   invalid: 0
   shift_u: 3.0431527542683954e+00
   shift_v: -3.2378525678326142e-01
   W: !!opencv-matrix
      rows: 1
      cols: 3
      dt: d
      data: [ 2.8484088302259406e-02, 1.8989247993614182e-03,
          7.3420595601896803e-07 ]
uncertainty:
   T_left_ir:
      names:
         - tx
         - ty
         - tz
         - rx
         - ry
         - rz
      stddev: !!opencv-matrix
         rows: 1
         cols: 6
         dt: d
         data: [ 1.0744456079916134e-01, 1.0495831112281155e-01,
             3.2233522898833289e-01, 5.8008599058761545e-02,
             7.2119816599647446e-02, 5.6252652457720832e-03 ]
      determined: 1
      note: "1 sigma of T_ir_left: translation mm, rotation vector deg"
   T_left_right:
      names:
         - tx
         - ty
         - tz
         - rx
         - ry
         - rz
      stddev: !!opencv-matrix
         rows: 1
         cols: 6
         dt: d
         data: [ 8.5460582499136364e-02, 7.6448627771096372e-02,
             1.5572886444347092e-01, 1.1129829615607130e-02,
             2.3444416084862588e-02, 3.3672940025968471e-03 ]
      determined: 1
      note: "1 sigma of T_right_left: translation mm, rotation vector deg"
   depth:
      names:
         - shift_u
         - shift_v
      stddev: !!opencv-matrix
         rows: 1
         cols: 2
         dt: d
         data: [ 1.8282453643574617e-01, 1.5574727579782713e-01 ]
      determined: 1
      note: "1 sigma, px; 0: held constant"
   depth_model:
      names:
         - w0
         - w1
      stddev: !!opencv-matrix
         rows: 1
         cols: 2
         dt: d
         data: [ 1.4861650283433602e-02, 4.8738336199338180e-03 ]
      determined: 1
      note: "1 sigma of the polynomial model\'s solve parameters (docs/joint.md, \"Gauge\")"
   ir:
      names:
         - fx
         - fy
         - cx
         - cy
         - k1
         - k2
         - p1
         - p2
         - k3
      stddev: !!opencv-matrix
         rows: 1
         cols: 9
         dt: d
         data: [ 3.5134157800783267e-01, 3.5126622853355421e-01,
             6.7845471286367742e-01, 6.0691626752979733e-01,
             3.0849361809901191e-03, 1.3743731612495921e-02,
             2.7536984675437915e-04, 3.2789216492218543e-04,
             1.8123106245520985e-02 ]
      determined: 1
      note: "1 sigma, px and unitless; 0: held constant"
   left:
      names:
         - fx
         - fy
         - cx
         - cy
         - k1
         - k2
         - k3
         - k4
      stddev: !!opencv-matrix
         rows: 1
         cols: 8
         dt: d
         data: [ 3.3290017764825802e-01, 3.3569760431836682e-01,
             5.6760469286226944e-01, 5.4131495914881189e-01,
             2.0775200877302018e-03, 5.0460985129829493e-03,
             4.8439119873205120e-03, 1.5537690184413528e-03 ]
      determined: 1
      note: "1 sigma, px and unitless; 0: held constant"
   right:
      names:
         - fx
         - fy
         - cx
         - cy
         - k1
         - k2
         - k3
         - k4
      stddev: !!opencv-matrix
         rows: 1
         cols: 8
         dt: d
         data: [ 3.4323098257917600e-01, 3.4679521705561511e-01,
             5.5974536915306861e-01, 5.3440071195766492e-01,
             2.0563206288747786e-03, 4.9727840021619304e-03,
             4.7782946706310227e-03, 1.5318387216316641e-03 ]
      determined: 1
      note: "1 sigma, px and unitless; 0: held constant"
provenance:
   method: "joint (rigcal, Ceres)"
   source: ds
