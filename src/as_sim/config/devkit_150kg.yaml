# engine_sim_node: the DevKit at 150 kg (design note §5). Any plant parameter
# of as_sim.params can be set here by name, in SI units.
mass: 150.0
cmd_timeout: 0.5
rate: 100.0
