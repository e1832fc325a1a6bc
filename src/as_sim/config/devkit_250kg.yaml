# engine_sim_node: the DevKit at 250 kg (design note §5). Any plant parameter
# of as_sim.params can be set here by name, in SI units.
mass: 250.0
cmd_timeout: 0.5
rate: 100.0
