# The simulator bridge's health counters (cumulative since start), published every
# status_period_cycles samples and when the run ends.
std_msgs/Header header
uint64 cycle
string mode                 # "lockstep" or "realtime"
uint64 commands_applied
uint64 commands_rejected    # NaN/Inf, wrong length, a cycle from the future (sample not yet published)
uint64 commands_duplicate   # a command for a cycle already answered (ignored); realtime: not sample 0's
                            # (re-published at start-up until answered)
uint64 commands_late        # realtime: arrived after the next tick (a deadline miss)
uint64 commands_missing     # realtime: no on-time command for a period (the newest one was held, or the
                            # watchdog's safe torque applied); ticks skipped after a stall of the loop included
uint64 efforts_saturated    # joint-periods where the command exceeded the torque limit
uint64 sensor_republishes   # a sample re-published while waiting for its command (lockstep: every
                            # republish_period_s; realtime: sample 0, every tick at start-up until answered)
# Real time: sensor-to-command latency, from the sensors' publication to the command's
# reception, both on the bridge's monotonic clock, over the run so far (ms).
float64 latency_p50_ms
float64 latency_p99_ms
float64 latency_max_ms
float64 step_time_p99_us    # the plant's own compute per period
string last_error
# Real-time watchdog (sim_bridge watchdog_cycles): no usable command for watchdog_cycles ticks
# -> the periods get the safe torque (watchdog_torque) until a command is applied again.
uint64 watchdog_trips         # times the watchdog tripped
uint64 cycles_under_watchdog  # periods integrated with the safe torque
bool watchdog_active          # the safe torque is applied now
# Lockstep stall (sim_bridge stall_timeout_s): one input awaited longer than stall_timeout_s.
uint64 stalls                 # stalls reported since start
bool stalled                  # the bridge is stalled now
string stall_reason           # the current stall: which input, on which topic, from whom ('' when not stalled)
