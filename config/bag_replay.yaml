# bag_replay: publish a rosbag2 bag at its recorded timing (ros2 bag play where it is absent).
# Loaded by the node itself as its defaults; also usable as a --params-file.
bag_replay:
  ros__parameters:
    bag: ''            # path of the bag directory; give it with --ros-args -p bag:=...
    rate: 1.0          # playback speed factor [-], 0.01 .. 100
    loop: false        # start again when the bag ends
    paused: false      # hold playback while true; settable at run time
    start_delay: 0.5   # [s] let DDS discovery match subscribers before the first message
    clock: 0.0         # [Hz] publish the bag's time on /clock (ros2 bag play --clock); 0 = off
    linger: 1.0        # [s] stay up after the last message for reliable / latched delivery
    # topics: every topic when unset (the default). Not written as [] here because rcl's
    # params-file parser cannot type an empty list; set e.g. topics: ['/joint_states'].
