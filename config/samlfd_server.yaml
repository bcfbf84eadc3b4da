# samlfd_server: learn a demonstration, compute SAMLfD similarity regions, reproduce.
# Loaded by the node itself as its defaults; also usable as a --params-file.
# Grid and metric settings take effect at the next ~/compute_regions.
samlfd_server:
  ros__parameters:
    demo_topic: /samlfd/demonstration        # nav_msgs/Path, reliable + transient local
    regions_topic: /samlfd/regions           # visualization_msgs/MarkerArray, latched
    reproduction_topic: /samlfd/reproduction # nav_msgs/Path, latched
    info_topic: /samlfd/reproduction_info    # diagnostic_msgs/DiagnosticStatus
    demo_bag: ''                 # bag to learn from at start-up; '' = wait for demo_topic
    frame_id: base_link          # the one frame of demonstrations and requests
    representations: [ja, lte, dmp]  # compared, in report order
    metric: frechet              # see `samlfd metrics`; e.g. dtw, hausdorff, sse
    points_per_dim: 9            # grid points per dimension (G = k^3), 2 .. 60
    half_width: 0.0              # [m] grid half-width per dimension; 0 = curve length / 4
    point_of_interest: start     # start, end or both: which GetPlan pose is read
    robust_threshold: 0.0        # [-] in (0, 1] for robust regions; 0 = off
    classifier_c: 100.0          # [-] C of the RBF support vector classifier
    selection: classifier        # classifier (the region's, as the paper) or exact
    auto_compute: true           # compute regions when a demonstration arrives
    n_samples: 200               # resample demonstrations longer than this; 0 = never
    resample_method: arc-length  # arc-length, time or douglas-peucker
    ja:
      lam: 30.0                  # [-] lambda on normalised time: a new start decays as exp(-lam t / 2)
    lte:
      constraints: hard          # hard (endpoints met exactly) or soft (weighted)
    dmp:
      K: 400.0                   # [-] stiffness on normalised time, damping 2 sqrt(K)
      n_basis: 50                # basis functions of the forcing term
      alpha_s: 8.0               # [-] phase decay
    marker_scale: 0.0            # [m] sphere size of the regions markers; 0 = auto
