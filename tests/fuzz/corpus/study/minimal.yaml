base: ../scenarios/paper.yaml
grid: {}
