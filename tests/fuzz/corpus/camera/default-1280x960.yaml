# 1280x960 camera with the same field of view as default-640x480.
image_width: 1280
image_height: 960
camera_name: default-1280x960
camera_matrix:
  rows: 3
  cols: 3
  data: [1600.0, 0.0, 639.5, 0.0, 1600.0, 479.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
