initial: {paper_case: [0, 0, 0]}
vision: {occlude: {feature: 0, from_s: 0}, noise_sigma: 255}
