"""The model-in-the-loop experiments on top of the vehicle (as_sim): one MiL
run (as_mil.mil, its filters and outputs; the `mil` command, as_mil.mil_cli),
the cases and their measures (as_mil.case), the paper's Fig. 12 from the
model (as_mil.fig12, as_mil.compliance), the tuning study (as_mil.study) and
the calibration of the plant from recorded bags (as_mil.calibrate). Light on
purpose: importing the package imports none of its parts."""
