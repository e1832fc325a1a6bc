"""The model-in-the-loop experiments on top of the vehicle (as_sim): the
calibration of the plant from recorded bags (as_mil.calibrate). Light on
purpose: importing the package imports none of its parts."""
