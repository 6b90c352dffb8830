# Every parameter of node 'replayer', at its default (generated from its setting() declarations;
# `ros2 run <package> replayer --help` prints the same). Use with --params-file FILE.
replayer:
  ros__parameters:
    # the recording to play: a .mcap file or a rosbag2 directory (required) (str)
    bag: ''
    # playback rate: 1 = recorded speed, 2 = twice as fast (float; in [1e-06, 1000000.0])
    rate: 1.0
    # ignore the recorded timing: publish each message at once (bool)
    as_fast_as_possible: false
    # topics to play (empty: every recorded topic) (str[])
    # topics: []   (empty)
    # OLD:=NEW: publish recorded topic OLD on NEW (str[])
    # remap: []   (empty)
    # start over when the end is reached (bool)
    loop: false
    # /clock: the recorded one, generated from the log times, or none (str; one of bag, log_time, none)
    clock: bag
    # play every intact part of a truncated or damaged recording (bool)
    recover: false
    # wait this long before the first message (float [s]; in [0.0, 3600.0])
    delay_s: 0.0
    # start once every played topic has a subscriber (bool)
    wait_for_subscribers: false
    # give up waiting for subscribers after this long (float [s]; in [0.0, 3600.0])
    wait_timeout_s: 30.0
