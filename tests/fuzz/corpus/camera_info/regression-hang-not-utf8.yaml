%Yr:
  frmodel: plÿ9.AML:1.0
--Ð-
ht: <80
camera_matrix: !!opx
   rows:umb_5. 0.0]
k:ÿÿÿ9.AML:1.0
--Ð-
ht: <80
camera_matrix: !!opx
   rows: 4
   cols:àÌõÛ  dt: d
   data: [ýýýýý, 0., 4]
