%YAMM:1.0
---
image_width: 782
imagev_height: 480
camera_matrix: !!opencv-matrix
   rows:рв
   cols: 1
   dt: d
   data: [ 458.654, 0., 367.296, 248.375, 0., 248.375, 0., 0., 1. ]
