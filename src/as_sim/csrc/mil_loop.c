/* mil_loop.c: see mil_loop.h. */
#include "mil_loop.h"

#define FMI2_DISCARD 2

static void keep(PlantRun *run, long k, PlantState *record, double *sent, double *reported,
                 const double out[2]) {
    record[k] = run->state;
    sent[2 * k] = out[0];
    sent[2 * k + 1] = out[1];
    if (reported) {
        reported[2 * k] = run->I_rep[0];
        reported[2 * k + 1] = run->I_rep[1];
    }
}

int mil_run(const PlantParams *p, PlantRun *run, long n, const double *command,
            MilFilter *f, PlantState *record, double *sent, double *reported, long *done) {
    const double h = p->h;
    PlantState *s = &run->state;
    *done = 0;
    for (long k = 0; k < n; k++) {
        const long step = (long)run->steps;
        double out[2] = {command[2 * k], command[2 * k + 1]};
        const double t = f ? f->start_time + (double)step * h : 0.0;
        if (f) {
            int status;
            if (f->measured_every > 0 && step % f->measured_every == 0) {
                if (f->measured_now)
                    plant_measured_motion(p, s, &f->pending[0], &f->pending[1]);
                status = f->set_real(f->component, f->vr_measured, 2, f->pending);
                if (status >= FMI2_DISCARD) {
                    f->status = status;
                    f->call = MIL_CALL_SET_MEASURED;
                    return MIL_FILTER_FAILED;
                }
                if (!f->measured_now)
                    plant_measured_motion(p, s, &f->pending[0], &f->pending[1]);
            }
            if (f->hold_every <= 1 || step % f->hold_every == 0) {
                status = f->set_real(f->component, f->vr_command, 2, out);
                if (status < FMI2_DISCARD) {
                    status = f->get_real(f->component, f->vr_output, 2, out);
                    if (status >= FMI2_DISCARD) f->call = MIL_CALL_GET_OUTPUT;
                } else {
                    f->call = MIL_CALL_SET_COMMAND;
                }
                if (status >= FMI2_DISCARD) {
                    f->status = status;
                    return MIL_FILTER_FAILED;
                }
                f->held[0] = out[0];
                f->held[1] = out[1];
            } else {
                out[0] = f->held[0];
                out[1] = f->held[1];
            }
        }
        const int result = plant_run_step(p, run, PLANT_VELOCITY, out[0], out[1]);
        if (result != PLANT_OK) return result;
        if (f) {
            const int status = f->do_step(f->component, t, h, 1);
            if (status >= FMI2_DISCARD) {
                f->status = status;
                f->call = MIL_CALL_DO_STEP;
                *done = k + 1;
                keep(run, k, record, sent, reported, out);
                return MIL_FILTER_FAILED;
            }
        }
        keep(run, k, record, sent, reported, out);
        *done = k + 1;
    }
    return PLANT_OK;
}
