# Estimation error against image noise (issue 22): the single-frame estimate and the EKF
# against their bounds, each frame's Cramér–Rao bound (pose_crb_rms_*) and the posterior CRB
# of the filtering problem (filter_pcrb_rms_*; Tichavský et al. 1998, the motion known
# exactly), both at the run's own centre error (centre_error_px); the consistency of both
# covariances (pose_nees_mean, filter_nees_mean: 6 when right). The default case
# (10, 10, 180), gain mode, 16 seeds.
# Run: pulsevs vary assets/studies/filter-bounds.yaml --out out/filter-bounds --plot
base: ../scenarios/default.yaml
vary:
  vision.seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
  vision.noise_sigma: [0.5, 2, 8, 16, 32, 64, 96, 160]
set:
  modes: [gain]
  vision.dump_images_every: 0
  vision.filter: ekf
table: [centre_error_px, pose_error_rms_m, pose_crb_rms_m, filter_error_rms_m,
        filter_pcrb_rms_m, pose_error_rms_rad, pose_crb_rms_rad, filter_error_rms_rad,
        filter_pcrb_rms_rad, pose_nees_mean, filter_nees_mean, filter_gated]
