initial: {paper_case: [10, 60, 180]}
control: {lambda: 1e9, e_final: 1e-12, duty_v: 0.5}
run: {max_time_s: 0.2}
