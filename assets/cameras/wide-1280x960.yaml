# Wide camera for the paper's cases through images (issue 12): 1280x960, fx = fy = 640 px,
# so the image spans ±1.0 × ±0.75 in the normalized plane: a field of view of 90° x 73.7°
# (the default 640x480 camera's is 43.6° x 33.4°). Every paper case whose plate faces the
# camera keeps its discs in view on the ideal trajectory (the (10, 60, ·) cases swing the
# feature centre out to x = 0.62). Principal point at the image centre, no distortion.
image_width: 1280
image_height: 960
camera_name: wide-1280x960
camera_matrix:
  rows: 3
  cols: 3
  data: [640.0, 0.0, 639.5, 0.0, 640.0, 479.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
