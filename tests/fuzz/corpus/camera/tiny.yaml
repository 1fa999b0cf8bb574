image_width: 1
image_height: 1
camera_matrix: {rows: 3, cols: 3, data: [1e-300, 0, 0, 0, 1e300, 0, 0, 0, 1]}
distortion_model: none
