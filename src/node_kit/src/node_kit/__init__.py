"""The node kit: what every node and tool of the stack shares (lockstep
simulated time, its recorder). Light on purpose: importing the package
imports nothing; its modules are imported by name."""
