#v-matr
   dt: d
   :1.
camera_matrix_matrix: #v-matr
   dt: d
   data: [ 4., 15 ]
