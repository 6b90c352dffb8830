# The leg-commutation state machine's phase, published every sample.
std_msgs/Header header
uint64 cycle                # the sample it was decided on

uint8 PHASE_STANDING = 0    # double support, before walking
uint8 PHASE_SINGLE_LEFT = 1 # single support on the left leg
uint8 PHASE_SINGLE_RIGHT = 2
uint8 PHASE_FALLEN = 3      # hip, torso or knee too low, or an unexpected lift-off: end of run
uint8 PHASE_STOPPED = 4     # commanded stop
uint8 phase
uint8 previous_phase
bool transition             # true on the sample where phase changed (an impact: the legs were relabelled)
uint32 step                 # completed steps (impacts) since walking began
float64 time_in_phase       # [s]
float64 theta_at_transition # theta of the old stance leg at the last impact [rad]
string reason               # why the last transition happened (e.g. "touchdown right, theta 0.19 rad")
