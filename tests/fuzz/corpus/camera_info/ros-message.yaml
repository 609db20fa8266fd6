header:
  frame_id: camera_color_optical_frame
height: 720
width: 1280
distortion_model: plumb_bob
d: [0.0, 0.0, 0.0, 0.0, 0.0]
k: [910.2, 0.0, 641.1, 0.0, 909.8, 362.5, 0.0, 0.0, 1.0]
