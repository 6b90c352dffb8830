# Every parameter of node 'live_view', at its default (generated from its setting() declarations;
# `ros2 run <package> live_view --help` prints the same). Use with --params-file FILE.
live_view:
  ros__parameters:
    # address the Foxglove WebSocket server binds (0.0.0.0: every interface; it has no authentication) (str)
    host: 127.0.0.1
    # TCP port of the Foxglove WebSocket server (0 = any free port) (int; in [0, 65535])
    port: 8765
    # the newest message of each topic is forwarded this often (float [Hz]; in [0.1, 1000.0])
    display_rate_hz: 30.0
    # extra topics to serve (name:=pkg/msg/Type), besides the graph's (str[])
    # topics: []   (empty)
    # also serve /rabbit/sim/plant (the bridge computes it only when subscribed) (bool)
    include_plant: false
    # write the bound port here once serving ('' = nowhere; tests, port 0) (str)
    port_file: ''
