initial: {pose: [0, 0, 0.5, 0, 0, 3.14159]}
time: {ts: 1.0e-300, tbar: 1.0e300}
modes: [pfm-grid]
