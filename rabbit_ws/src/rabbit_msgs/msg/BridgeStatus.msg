# The simulator bridge's health counters (cumulative), published once a second of sim time
# and on change of mode.
std_msgs/Header header
uint64 cycle
string mode                 # "lockstep" or "realtime"
uint64 commands_applied
uint64 commands_rejected    # NaN/Inf, wrong length, wrong cycle
uint64 commands_late        # realtime: arrived after the next tick (applied one period late)
uint64 commands_missing     # realtime: no command for a period (last one held)
uint64 efforts_saturated    # joint-periods where the command exceeded the torque limit
uint64 sensor_republishes   # lockstep: cycle re-published while waiting for its command
string last_error
