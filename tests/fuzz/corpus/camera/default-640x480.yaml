# Default camera: 640x480, fx = fy = 800 px, principal point at the image centre in
# OpenCV's convention (pixel (0,0) centred at (0,0)), no distortion.
image_width: 640
image_height: 480
camera_name: default-640x480
camera_matrix:
  rows: 3
  cols: 3
  data: [800.0, 0.0, 319.5, 0.0, 800.0, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
