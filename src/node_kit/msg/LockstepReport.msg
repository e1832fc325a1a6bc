# What a node of a lockstep run has done so far (node_kit.lockstep): sent on
# /lockstep/reports after each tick of its own work and after each message it
# handled, so that the clock master knows when a tick is over.
string node            # the node's resolved name
bool ready             # its topics and timers are all made (the start waits for it)
bool ticks             # whether it has work of its own on the clock (then `done` counts)
time done              # the last tick whose own work it has finished
bool leaving           # its part of the run is over (the commander played its profile)
string[] published     # the topics it publishes (resolved names) ...
uint64[] sent          # ... the messages it has published on each, in all ...
uint32[] subscribers   # ... and the subscribers connected to each, now
string[] subscribed    # the topics it subscribes ...
uint64[] received      # ... the messages it has handled from each, in all ...
uint32[] publishers    # ... and the publishers connected to each, now
