base: ../scenarios/default.yaml
grid: {seeds: {first: 2147483647, count: 1}, latency_frames: [0, 1000]}
max_time_s: 100000
