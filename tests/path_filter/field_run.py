"""Run a filter (reference or FMU) over a profile at 1 ms, the MIL order of
design note §7.5: set inputs -> read outputs -> step."""
from __future__ import annotations

import numpy as np

H = 0.001


def run_reference(filt, profile):
    rows = []
    n = int(round(profile.duration / H))
    for k in range(n + 1):
        t = k * H
        v, w = profile.command(t)
        filt.set_inputs(v, w)
        v_fil, w_fil = filt.outputs()
        rows.append((t, v, w, v_fil, w_fil, filt.dphi, filt.phi_hat, filt.w_hat))
        filt.do_step(H)
    return np.array(rows)


def run_fmu(adapter, profile):
    """The same through FMIAdapter: inputs set for each 1 ms step, sampled on its grid."""
    rows = []
    n = int(round(profile.duration / H))
    adapter.exit_initialization_mode(0.0)
    for k in range(n + 1):
        t = k * H
        v, w = profile.command(t)
        adapter.set_input_value("v_des", t, v)
        adapter.set_input_value("w_des", t, w)
        adapter.do_steps_until(t)  # sets the inputs at t: outputs are g(x(t), u(t))
        rows.append((t, v, w, adapter.get_output_value("v_fil"),
                     adapter.get_output_value("w_fil"), adapter.get_value("dphi"),
                     adapter.get_output_value("phi_hat"), adapter.get_output_value("w_hat")))
    return np.array(rows)
