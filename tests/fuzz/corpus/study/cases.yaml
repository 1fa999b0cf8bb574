base: ../scenarios/default.yaml
grid: {cases: [[0, 0, 0], [90, 90, 180]], noise_sigma: [0, 1e-320], drop_probability: [0.999999]}
