image_width: 640
image_height: 480
camera_matrix: {rows: 3, cols: 3, data: [800, 0, 319.5, 0, 800, 239.5, 0, 0, 1]}
distortion_model: radtan
distortion_coefficients: {rows: 1, cols: 4, data: [0.1, -0.2, 0, 0]}
