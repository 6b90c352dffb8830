# Debounced leg-end contacts from the encoder driver, (left, right).
std_msgs/Header header      # stamp: sample time
uint64 cycle                # the RawSensors.cycle this state comes from
bool[2] raw                 # switch states as read this sample
bool[2] contact             # debounced: true once the switch has read closed for debounce_cycles samples
uint32[2] bounces           # switch changes rejected by the debounce since start, per leg
